// scene_study.h — `partsim study SCENE.toml`: the user's own scene run (no rendering) by each
// integrator over a sweep of steps (dopri5: of tolerances), each run's positions at the
// output frames compared, particle by particle (matched by id), with a fine-step reference;
// the cost measured; the cheapest stable setting that meets --tolerance recommended, with
// the [solver] lines to paste. Writes DIR/study.csv, DIR/study.md, DIR/reference.csv and
// the work-precision plot DIR/<name>.png.
#pragma once

#include "app/study.h"

namespace partsim {

int cmdSceneStudy(const StudyOptions& o);

}  // namespace partsim
