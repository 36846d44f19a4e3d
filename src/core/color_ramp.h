// color_ramp.h — a piecewise-linear colour ramp: the particles' colour maps (sim/emitter.h
// ColorMap) and the colour bar drawn beside them (io/overlay_draw.h) read the same colours.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <vector>

namespace partsim {

// The colour at s in [0, 1] (clamped) of equally spaced `stops` (at least one): stop i at
// s = i / (n - 1), linear in between.
inline std::array<float, 3> rampAt(const std::vector<std::array<float, 3>>& stops, double s) {
  s = std::clamp(s, 0.0, 1.0);
  if (stops.size() == 1) return stops[0];
  const double pos = s * static_cast<double>(stops.size() - 1);
  const auto i = std::min(static_cast<std::size_t>(pos), stops.size() - 2);
  const auto u = static_cast<float>(pos - static_cast<double>(i));
  std::array<float, 3> c{};
  for (int k = 0; k < 3; ++k) c[k] = (1.0f - u) * stops[i][k] + u * stops[i + 1][k];
  return c;
}

}  // namespace partsim
