#version 330 core
// shadow.frag.glsl — a soft blob, (1 - d^2)^2 of the normalised distance d from its centre
// (smooth, zero at the rim), output as the factor the ground's colour is multiplied by; it
// fades with the ground itself into the background (the same fog as ground.frag.glsl).
// DROP_SHADOW: the disc's darkness goes to the drop layer's one channel, red (blended by
// GL_MAX: overlapping drop shadows take the darkest, they do not multiply);
// drop_shadow_apply.frag.glsl applies it.

in vec2 v_local;
in vec2 v_ground;
flat in float v_darkness;

uniform vec2 u_center;  // the ground square's centre (x, z)
uniform float u_extent;

out vec4 o_factor;

void main() {
  float d2 = dot(v_local, v_local);
  if (d2 >= 1.0) discard;
  float blob = (1.0 - d2) * (1.0 - d2);
  float ground = 1.0 - smoothstep(0.45, 1.0, length(v_ground - u_center) / u_extent);
#ifdef DROP_SHADOW
  o_factor = vec4(v_darkness * blob * ground, 0.0, 0.0, 0.0);
#else
  o_factor = vec4(vec3(1.0 - v_darkness * blob * ground), 1.0);
#endif
}
