#version 330 core
// trail.frag.glsl — a ribbon's colour with its age alpha, faded to nothing over the outer pixel
// of each edge (analytic antialiasing; MSAA smooths the ends), scaled for sub-pixel widths.

in vec4 v_color;
noperspective in float v_across;

uniform float u_halfWidth;   // pixels
uniform float u_alphaScale;  // < 1 for ribbons thinner than the one pixel they are drawn with

out vec4 o_color;

void main() {
  float coverage = clamp(u_halfWidth + 0.5 - abs(v_across), 0.0, 1.0);
  float alpha = v_color.a * coverage * u_alphaScale;
  if (alpha <= 0.0) discard;
  o_color = vec4(v_color.rgb, alpha);
}
