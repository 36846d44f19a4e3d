#version 330 core
// surface.vert.glsl — a vertex of a flat face of a shown collider (a box face or a plane patch,
// surface_pass.cpp): world position, the face's normal, where the vertex lies on the face in
// metres from one corner (for the edge lines) and the face's size, and the face's colour with
// its opacity.

layout(location = 0) in vec3 a_position;  // world, metres
layout(location = 1) in vec3 a_normal;    // world, unit
layout(location = 2) in vec2 a_onFace;    // metres along the face's two edges from a corner
layout(location = 3) in vec2 a_faceSize;  // the face's two edge lengths, metres
layout(location = 4) in vec4 a_color;     // rgb, opacity

uniform mat4 u_viewProjection;

out vec3 v_world;
flat out vec3 v_normal;
out vec2 v_onFace;
flat out vec2 v_faceSize;
flat out vec4 v_color;

void main() {
  v_world = a_position;
  v_normal = a_normal;
  v_onFace = a_onFace;
  v_faceSize = a_faceSize;
  v_color = a_color;
  gl_Position = u_viewProjection * vec4(a_position, 1.0);
}
