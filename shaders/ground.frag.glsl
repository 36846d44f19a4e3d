#version 330 core
// ground.frag.glsl — a box-filtered checkerboard (the analytic integral of the checker over
// the pixel's footprint, from fwidth), so distant tiles blend to their average instead of
// shimmering; lit like the spheres, and faded into the background towards the edge.

in vec3 v_world;

uniform vec2 u_center;
uniform float u_extent;
uniform float u_tile;
uniform vec3 u_colorA;
uniform vec3 u_colorB;
uniform vec3 u_background;
uniform vec3 u_light;  // towards the light, world space, unit

out vec4 o_color;

// An antiderivative of the 1D square wave of period 2 (-1 on [0,1), +1 on [1,2)): a triangle
// wave, so (F(b) - F(a)) / (b - a) is the wave's mean over [a, b].
vec2 squareWaveIntegral(vec2 x) {
  return 2.0 * abs(fract(x * 0.5) - 0.5);
}

void main() {
  vec2 p = v_world.xz / u_tile;
  vec2 w = max(fwidth(p) * 1.2, vec2(1e-4));  // footprint, slightly widened against moire
  vec2 i = (squareWaveIntegral(p + 0.5 * w) - squareWaveIntegral(p - 0.5 * w)) / w;
  float b = 0.5 - 0.5 * i.x * i.y;  // 0: colour A, 1: colour B
  vec3 albedo = mix(u_colorA, u_colorB, b);

  float light = 0.34 + 0.7 * max(u_light.y, 0.0);
  vec3 color = albedo * light;

  float d = length(v_world.xz - u_center) / u_extent;
  float fog = smoothstep(0.45, 1.0, d);
  o_color = vec4(mix(color, u_background, fog), 1.0);
}
