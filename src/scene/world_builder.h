// world_builder.h — SceneSpec -> World: one object per declared effect, nothing else.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "scene/scene_spec.h"
#include "sim/world.h"

namespace partsim {

// With `stop` (core/stop_flag.h), the build polls it (every kStopPollParticles particles
// placed, and between effects) and throws InterruptedError when asked; the world keeps it
// (World::setStopFlag) and polls it while stepping.
std::unique_ptr<World> buildWorld(const SceneSpec& spec, const StopFlag* stop = nullptr);

// The worlds a run steps: one, or one per [compare] integrator (lanes drawn side by side).
std::vector<std::unique_ptr<World>> buildLanes(const SceneSpec& spec,
                                               const StopFlag* stop = nullptr);
// Where lane k of n is drawn: shifted by (k - (n-1)/2) · [compare] offset.
std::array<float, 3> laneOffset(const SceneSpec& spec, std::size_t k, std::size_t n);
// The picture of all lanes at this moment (one lane: its own frame; several: side by side).
// `scratch` is reused between calls.
void fillLanesFrame(const SceneSpec& spec, std::vector<std::unique_ptr<World>>& lanes, Frame& out,
                    Frame& scratch);

}  // namespace partsim
