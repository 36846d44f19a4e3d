#version 330 core
// trail.vert.glsl — a trail point to clip space; trail.geom.glsl turns segments into ribbons.

layout(location = 0) in vec3 a_position;  // world, metres
layout(location = 1) in vec4 a_color;     // rgb, and alpha from the point's age

uniform mat4 u_viewProjection;

out vec4 vg_color;

void main() {
  vg_color = a_color;
  gl_Position = u_viewProjection * vec4(a_position, 1.0);
}
