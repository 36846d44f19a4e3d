// world_builder.h — SceneSpec -> World: one object per declared effect, nothing else.
#pragma once

#include <memory>

#include "scene/scene_spec.h"
#include "sim/world.h"

namespace partsim {

std::unique_ptr<World> buildWorld(const SceneSpec& spec);

}  // namespace partsim
