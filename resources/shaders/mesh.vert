// Mesh vertex shader of render::MeshRasterizer. OpenCV camera (x right, y down, z forward);
// u_clip_from_world is built from fx fy cx cy so that window pixel centres are the core's pixel
// centres (i + 0.5, j + 0.5) and row 0 of the framebuffer is the top image row.
#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_color;
layout(location = 3) in vec2 a_uv;
layout(location = 4) in float a_label;

uniform mat4 u_clip_from_world;
uniform mat4 u_cam_from_world;

out vec3 v_position_world;
out vec3 v_normal_world;
out vec3 v_color;
out vec2 v_uv;
flat out float v_label;
out float v_depth;

void main() {
  vec4 p = vec4(a_position, 1.0);
  v_position_world = a_position;
  v_normal_world = a_normal;
  v_color = a_color;
  v_uv = a_uv;
  v_label = a_label;
  v_depth = (u_cam_from_world * p).z;  // metric distance along the camera z axis
  gl_Position = u_clip_from_world * p;
}
