// compare.h — `partsim compare SCENE.toml --integrators a,b,c`: the scene once per integrator,
// each in its own World, drawn as tiles of one video (grid, labels with dt, measured cost per
// frame, position error against a fine-step reference and energy balance, updated every
// frame). An integrator that blows up freezes on its last good frame, marked UNSTABLE, and
// the others go on; exit 0 when the video was written. See README "compare".
#pragma once

#include <string>

#include "scene/overrides.h"

namespace partsim {

struct CompareOptions {
  std::string scene;
  std::string integrators;  // comma-separated; "" = the default set (see cmd_compare.cpp)
  Overrides overrides;      // --size (the whole video), --fps, --duration, --dt
  std::string outDir;       // "" = output/<name>-compare
  bool png = true;
  bool quiet = false;
  // The error reference: `reference` at (the tiles' step) / referenceSubsteps (0 = none).
  // "" = rk4, or implicit-euler when the scene's own integrator is (stiff springs).
  std::string reference;
  int referenceSubsteps = 16;
  // The predictability horizon: the first frame time at which a tile's RMS error against the
  // reference exceeds this (m). In a chaotic scene the final error says little; the horizon
  // is how long each integrator's answer can be trusted.
  double horizonError = 0.01;
};

int cmdCompare(const CompareOptions& o);

}  // namespace partsim
