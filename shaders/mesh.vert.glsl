#version 330 core
// mesh.vert.glsl — a world-space mesh vertex with its (unnormalised) smooth normal, which the
// CPU accumulates from the deformed mesh every frame (mesh_pass.cpp).

layout(location = 0) in vec3 a_position;  // world, metres
layout(location = 1) in vec3 a_normal;    // world, area-weighted sum of face normals

uniform mat4 u_viewProjection;

out vec3 v_world;
out vec3 v_normal;

void main() {
  v_world = a_position;
  v_normal = a_normal;
  gl_Position = u_viewProjection * vec4(a_position, 1.0);
}
