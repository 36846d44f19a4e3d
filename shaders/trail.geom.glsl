#version 330 core
// trail.geom.glsl — one trail segment (p1, p2) with its neighbours (p0, p3; an end point is its
// own neighbour) becomes a screen-space quad of constant pixel width. Each end is offset along
// the mitre of the joint there (the bisector of the two segments' directions, lengthened by
// 1 / cos(half the turn), capped for sharp turns), computed from the same inputs in the same
// order by both segments that share the joint, so they meet exactly: no overlap (which would
// double the blending) and no gap. The quad is half a pixel wider on each side than the ribbon
// so trail.frag.glsl can fade the edge over one pixel. A segment crossing the near plane is cut
// there (screen positions need w > 0); the joint at a cut end is square.

layout(lines_adjacency) in;
layout(triangle_strip, max_vertices = 4) out;

in vec4 vg_color[];

uniform vec2 u_viewport;    // pixels
uniform float u_halfWidth;  // half the ribbon's width, pixels

out vec4 v_color;
noperspective out float v_across;  // signed pixels from the centre line

const float kMinCosHalf = 0.25;  // mitres at most 4 half-widths long
const float kTiny = 1e-4;        // pixels: shorter segments have no direction

float nearDistance(vec4 c) { return c.z + c.w; }  // > 0: in front of the near plane

vec2 toPixels(vec4 c) { return c.xy / c.w * (0.5 * u_viewport); }  // from the view's centre

vec2 perp(vec2 d) { return vec2(-d.y, d.x); }

// The offset (per pixel of half-width) at a joint between directions `before` and `after`.
vec2 mitre(vec2 before, vec2 after) {
  vec2 sum = before + after;
  float len = length(sum);
  if (len < 1e-3) return perp(after);  // a U-turn: no mitre
  return perp(sum / len) / max(0.5 * len, kMinCosHalf);
}

void emit(vec4 clip, vec2 offsetPixels, float across, vec4 color) {
  clip.xy += offsetPixels / (0.5 * u_viewport) * clip.w;
  gl_Position = clip;
  v_color = color;
  v_across = across;
  EmitVertex();
}

void main() {
  vec4 c1 = gl_in[1].gl_Position;
  vec4 c2 = gl_in[2].gl_Position;
  vec4 color1 = vg_color[1];
  vec4 color2 = vg_color[2];
  float d1 = nearDistance(c1);
  float d2 = nearDistance(c2);
  if (!(d1 > 0.0 || d2 > 0.0)) return;  // wholly behind the near plane (or NaN)
  bool cut1 = false, cut2 = false;
  if (d1 <= 0.0) {
    float t = d1 / (d1 - d2);
    c1 = mix(c1, c2, t);
    color1 = mix(color1, color2, t);
    cut1 = true;
  } else if (d2 <= 0.0) {
    float t = d2 / (d2 - d1);
    c2 = mix(c2, c1, t);
    color2 = mix(color2, color1, t);
    cut2 = true;
  }
  vec2 p1 = toPixels(c1);
  vec2 p2 = toPixels(c2);
  if (length(p2 - p1) < kTiny) return;
  vec2 along = normalize(p2 - p1);

  vec2 before = along;
  vec4 c0 = gl_in[0].gl_Position;
  if (!cut1 && nearDistance(c0) > 0.0) {
    vec2 p0 = toPixels(c0);
    if (length(p1 - p0) >= kTiny) before = normalize(p1 - p0);
  }
  vec2 after = along;
  vec4 c3 = gl_in[3].gl_Position;
  if (!cut2 && nearDistance(c3) > 0.0) {
    vec2 p3 = toPixels(c3);
    if (length(p3 - p2) >= kTiny) after = normalize(p3 - p2);
  }

  float reach = u_halfWidth + 0.5;  // ribbon plus the fading pixel
  vec2 o1 = mitre(before, along) * reach;
  vec2 o2 = mitre(along, after) * reach;
  emit(c1, o1, reach, color1);
  emit(c1, -o1, -reach, color1);
  emit(c2, o2, reach, color2);
  emit(c2, -o2, -reach, color2);
  EndPrimitive();
}
