// drop_lines.h — depth cue lines: for each particle high above the ground, a thin vertical
// line from its centre straight down to the ground plane, drawn by the trail pass as an
// opaque two-point polyline (depth tested, so the sphere hides the part inside it). Where the
// line meets the ground says where the particle is over the floor; its length, how high.
// Usage: TrailDraw lines; dropLines(frame, spec, lines);  // then TrailPass draws it
#pragma once

#include "core/frame.h"
#include "core/view.h"

namespace partsim {

// Width of a drop line in pixels at 720 rows (scaled with the image like a trail's width).
inline constexpr float kDropLineWidth = 1.5f;
// A drop line's colour is its particle's, this much darker.
inline constexpr float kDropLineShade = 0.7f;

// Replaces `out` with one line per particle whose centre is more than spec.dropLineMinHeight
// above spec.groundHeight (particles with a non-finite position get none): from the centre
// (x, y, z) to (x, groundHeight, z), in the particle's colour times kDropLineShade.
void dropLines(const Frame& frame, const RenderSpec& spec, TrailDraw& out);

}  // namespace partsim
