// frame.h — the plain data that flows from the simulation to the renderer.
// The world fills a Frame; the renderer draws one. No GL, no forces: just arrays.
// Positions/colours are float (drawing precision); the simulation keeps doubles.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace partsim {

struct Frame {
  int index = 0;      // output frame number, 0-based
  double time = 0.0;  // simulated time of this frame, seconds

  std::vector<float> positions;  // xyz per particle, metres
  std::vector<float> colors;     // rgb per particle, linear 0..1
  std::vector<float> radii;      // one per particle, metres (drawing size)

  std::size_t particleCount() const { return radii.size(); }
  void clear() {
    positions.clear();
    colors.clear();
    radii.clear();
  }
};

}  // namespace partsim
