// draw_reader.h — the [render] keys that draw the model (springs, arrows, trail_particles)
// into SceneSpec::draw (internal to scene/; see sim/model_draw.h for what they draw).
#pragma once

#include <cstddef>
#include <string>

#include "scene/scene_spec.h"
#include "scene/toml.h"

namespace partsim {

class TableReader;

// springs, spring_color, spring_width, strain_range, arrows, arrow_particles, arrow_scale,
// arrow_color, arrow_width, trail_particles (after trails, which it needs).
void readModelDraw(TableReader& r, SceneSpec& s);
// The `trail` key of a [[particle]] (true / false) or a [[rope]] ("none", "end", "all"), whose
// particles are s.particles[first, first + count): the chosen ones join trail_particles.
void readEntityTrail(TableReader& r, SceneSpec& s, std::size_t first, std::size_t count, bool rope);
// After every table is read: arrow_particles and trail_particles name particles the scene has
// (its fixed ones: [[particle]], [[rope]], [[particles]], [[cloth]], in that order), and force
// arrows need forces (not a [[field]] scene); the chosen trails sorted, each once.
void checkModelDraw(const toml::table& root, const std::string& path, SceneSpec& s);

}  // namespace partsim
