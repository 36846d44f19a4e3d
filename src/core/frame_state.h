// frame_state.h — the simulation state of one output frame as the trace sees it: time, the
// live particles' ids (ascending) and their positions and velocities as doubles. A Frame
// (what is drawn) plus TraceRows is everything the frame cache stores (io/frame_cache.h).
#pragma once

#include <cstdint>
#include <vector>

namespace partsim {

struct TraceRows {
  double t = 0.0;
  std::vector<std::uint64_t> ids;  // ascending
  std::vector<double> x, v;        // 3 per particle
  std::size_t count() const { return ids.size(); }
};

}  // namespace partsim
