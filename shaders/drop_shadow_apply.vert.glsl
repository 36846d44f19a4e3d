#version 330 core
// drop_shadow_apply.vert.glsl — one triangle that covers the viewport (corners from gl_VertexID).

void main() {
  vec2 corner = vec2(float((gl_VertexID & 1) * 4), float((gl_VertexID >> 1) * 4)) - 1.0;
  gl_Position = vec4(corner, 0.0, 1.0);
}
