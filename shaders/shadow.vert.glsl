#version 330 core
// shadow.vert.glsl — one contact-shadow disc per instance: a square of side 2 * radius lying in
// the ground plane y = u_height (corners from gl_VertexID; a 4-vertex strip).

layout(location = 0) in vec4 a_disc;  // centre x, centre z, radius (metres), darkness 0..1

uniform mat4 u_viewProjection;
uniform float u_height;

out vec2 v_local;   // -1..1 across the square
out vec2 v_ground;  // world x, z
flat out float v_darkness;

void main() {
  v_local = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1)) * 2.0 - 1.0;
  v_ground = a_disc.xy + v_local * a_disc.z;
  v_darkness = a_disc.w;
  gl_Position = u_viewProjection * vec4(v_ground.x, u_height, v_ground.y, 1.0);
}
