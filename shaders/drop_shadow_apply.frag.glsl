#version 330 core
// drop_shadow_apply.frag.glsl — multiplies every pixel by (1 - its alpha), the drop shadows'
// darkness, and sets alpha back to 1, through the blend function (shadow_pass.cpp): the
// colour written here is only the blend's source, (0, 0, 0, 1).

out vec4 o_color;

void main() { o_color = vec4(0.0, 0.0, 0.0, 1.0); }
