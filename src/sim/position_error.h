// position_error.h — how far a run's particles are from a reference run's at the same moment,
// matching particles by id (stable for a particle's life, never reused: the same scene and
// seed give the same ids in both runs). Used by `partsim compare` against a fine-step run.
// Only particles alive in both and free in the run (inverse mass > 0) count: pinned ones
// never move and would only dilute the RMS.
#pragma once

#include <cstddef>

#include "sim/particle_system.h"

namespace partsim {

struct PositionError {
  double rms = 0.0;         // sqrt(mean over matched particles of |x - x_ref|²), metres
  double max = 0.0;         // largest |x - x_ref|, metres
  std::size_t matched = 0;  // particles that counted (0: rms and max are meaningless)
};

PositionError positionError(const ParticleSystem& run, const ParticleSystem& reference);

}  // namespace partsim
