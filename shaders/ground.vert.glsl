#version 330 core
// ground.vert.glsl — the ground square, two triangles made from gl_VertexID (a 4-vertex
// strip; no vertex buffer): centre u_center (x, z), half-size u_extent, at height u_height.

uniform mat4 u_viewProjection;
uniform vec2 u_center;
uniform float u_extent;
uniform float u_height;

out vec3 v_world;

void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1)) * 2.0 - 1.0;
  v_world = vec3(u_center.x + corner.x * u_extent, u_height, u_center.y + corner.y * u_extent);
  gl_Position = u_viewProjection * vec4(v_world, 1.0);
}
