#version 330 core
// drop_shadow_apply.frag.glsl — multiplies every pixel by (1 - the drop layer's darkness there)
// through the blend function (shadow_pass.cpp: destination *= 1 - source alpha): the colour
// written here is only the blend's source, (0, 0, 0, darkness). The layer has the target's
// size in pixels, so the pixel is fetched as it is (no filtering).

uniform sampler2D u_layer;

out vec4 o_color;

void main() { o_color = vec4(0.0, 0.0, 0.0, texelFetch(u_layer, ivec2(gl_FragCoord.xy), 0).r); }
