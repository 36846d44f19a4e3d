// constraint_reader.h — reading [[constraint]], [[rope]] and [constraints] into
// SceneSpec::constraints (internal to scene/; see sim/constraints.h for what they simulate).
#pragma once

#include <cstddef>
#include <string>

#include "scene/scene_spec.h"
#include "scene/toml.h"

namespace partsim {

class TableReader;

// One [[constraint]]: its type's keys, with `a` (and `b`) indices of the first
// `particleCount` [[particle]] entries; a length left out is the initial distance.
void readConstraint(TableReader& r, SceneSpec& s, std::size_t particleCount);
// [constraints]: method, ks, kd, tolerance, max_iterations.
void readConstraintSettings(TableReader& r, SceneSpec& s);
// One [[rope]]: its particles appended to s.particles, its links to s.constraints (rods) or
// s.springs.
void readRope(TableReader& r, SceneSpec& s);
// After every table is read: lagrange constraints need an integrator that calls derivEval
// (not implicit-euler), in [solver] and in every [compare] lane.
void checkConstraintIntegrators(const toml::table& root, const std::string& path,
                                const SceneSpec& s);

}  // namespace partsim
