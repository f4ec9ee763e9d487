// Auxiliary pass: r = depth along the camera z axis (metres), g = label, b = 1 (coverage).
#version 330 core
in vec3 v_position_world;
in vec3 v_normal_world;
in vec3 v_color;
in vec2 v_uv;
flat in float v_label;
in float v_depth;

layout(location = 0) out vec4 out_aux;

void main() { out_aux = vec4(v_depth, v_label, 1.0, 0.0); }
