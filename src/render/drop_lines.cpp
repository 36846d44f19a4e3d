// drop_lines.cpp — the drop lines of a frame as one TrailDraw (no fade: opaque lines).
#include "render/drop_lines.h"

#include <cmath>
#include <cstdint>

namespace partsim {

void dropLines(const Frame& frame, const RenderSpec& spec, TrailDraw& out) {
  out.points.clear();
  out.colors.clear();
  out.offsets.assign(1, 0);
  out.width = kDropLineWidth;
  out.fade = false;
  const std::size_t n = frame.particleCount();
  for (std::size_t i = 0; i < n; ++i) {
    const float* x = &frame.positions[3 * i];
    if (!(std::isfinite(x[0]) && std::isfinite(x[2]))) continue;
    if (!(x[1] - spec.groundHeight > spec.dropLineMinHeight) || !std::isfinite(x[1])) continue;
    out.points.insert(out.points.end(), {x[0], x[1], x[2], x[0], spec.groundHeight, x[2]});
    for (int end = 0; end < 2; ++end)
      for (std::size_t c = 0; c < 3; ++c)
        out.colors.push_back(kDropLineShade * frame.colors[3 * i + c]);
    out.offsets.push_back(static_cast<std::uint32_t>(out.points.size() / 3));
  }
}

}  // namespace partsim
