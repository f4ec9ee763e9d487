// Colour pass: vertex colour x texture x (ambient + diffuse Lambert from a world-fixed light),
// two-sided (the normal is flipped to face the camera, for thin leaves).
#version 330 core
in vec3 v_position_world;
in vec3 v_normal_world;
in vec3 v_color;
in vec2 v_uv;
flat in float v_label;
in float v_depth;

uniform sampler2D u_texture;
uniform int u_use_texture;
uniform vec3 u_eye_world;
uniform vec3 u_light_dir_world;  // unit, toward the light
uniform float u_ambient;
uniform float u_diffuse;
uniform float u_backlight;       // light through thin organs when lit from behind

layout(location = 0) out vec4 out_color;

void main() {
  vec3 n = normalize(v_normal_world);
  vec3 to_eye = normalize(u_eye_world - v_position_world);
  if (dot(n, to_eye) < 0.0) n = -n;
  float lambert = max(dot(n, u_light_dir_world), 0.0);
  float through = max(-dot(n, u_light_dir_world), 0.0) * u_backlight;
  vec3 tex = u_use_texture != 0 ? texture(u_texture, v_uv).rgb : vec3(1.0);
  vec3 c = v_color * tex * (u_ambient + u_diffuse * lambert + through);
  out_color = vec4(clamp(c, 0.0, 1.0), 1.0);
}
