// check_warnings.h — what `partsim check` warns about before a run: effects too stiff for the
// step and the integrator (the culprit named, with its number against the integrator's
// limit), colliders no particle can reach, a hidden plane that holds everything above the
// drawn ground, every particle starting behind a plane, a drawn sphere whose size disagrees
// with where particles stop, and a run whose size (time, output, memory) is above a
// threshold. Everything is computed from the scene as validated (SceneSpec), before anything
// is built. The rules and their numbers: docs/notes-app.md#check-warnings.
#pragma once

#include <string>
#include <vector>

#include "scene/scene_spec.h"

namespace partsim {

struct CheckWarning {
  std::string kind;     // "stiffness", "speed", "unreachable", "hidden-floor", "wrong-side",
                        // "collider-radius", "run-time", "output-size", "memory"
  std::string message;  // one line, names the effect or collider (by [[table]] index)
};

// The run's size as `render` (PNG frames and the MP4) would make it.
struct RunSize {
  long long frames = 0;
  double steps = 0;           // integrator steps, all frames (and [compare] lanes) together
  double particleSteps = 0;   // steps x particles, from maxParticleEstimate()
  double outputBytes = 0;     // PNG frames + MP4
  double seconds = 0;         // estimated wall time (order of magnitude)
  double memoryBytes = 0;     // the memory estimate (memory_estimate.h), filled by the caller
  double availableBytes = 0;  // availableMemory(), filled by the caller
};

RunSize estimateRunSize(const SceneSpec& s);

// Thresholds of the run-size warnings.
struct RunLimits {
  double seconds = 3600.0;      // an hour
  double outputBytes = 10e9;    // 10 GB
  double memoryFraction = 0.5;  // of the memory available
};

std::vector<CheckWarning> checkWarnings(const SceneSpec& s, const RunSize& size,
                                        const RunLimits& limits = {});

}  // namespace partsim
