// overlay_reader.h — reading the [overlay] table into SceneSpec::overlay (internal to scene/;
// what it draws: scene/overlay_spec.h, app/overlay.h).
#pragma once

#include "scene/scene_spec.h"

namespace partsim {

class TableReader;

// [overlay]: title, captions, corner, time, solver, lane_labels, lane_label_at, color_bar.
// The table's presence turns the corner box on.
void readOverlay(TableReader& r, SceneSpec& s);

}  // namespace partsim
