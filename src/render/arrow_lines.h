// arrow_lines.h — a Frame's arrows (core/frame.h ArrowDraw) as opaque trail lines for the trail
// pass: the shaft from tail to tip and a head of two barbs at the tip, built in the plane of the
// shaft and the line of sight, so the head is seen open from wherever the camera is.
#pragma once

#include <glm/glm.hpp>
#include <vector>

#include "core/frame.h"

namespace partsim {

// Each barb runs back from the tip by kHeadLength·|tip − tail| along the shaft, and off it by
// kHeadHalfWidth times that, on either side. An arrow shorter than 1e-9 m draws nothing.
inline constexpr float kArrowHeadLength = 0.22f;
inline constexpr float kArrowHeadHalfWidth = 0.45f;

// Replaces `out` with one trail set per run of arrows of the same width (the pass draws a set
// at one width): three two-point lines per arrow (shaft, two barbs).
void arrowLines(const std::vector<ArrowDraw>& arrows, const glm::vec3& eye,
                std::vector<TrailDraw>& out);

}  // namespace partsim
