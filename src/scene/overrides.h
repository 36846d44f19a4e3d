// overrides.h — command-line values that win over a scene's (CONTRACT.md), and loading a
// scene with them applied and validated.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "scene/scene_spec.h"

namespace partsim {

struct Overrides {  // command-line values, which win over the scene's
  std::optional<int> width, height, fps;
  std::optional<double> duration, dt;
  std::optional<std::string> integrator;
  std::optional<unsigned long long> seed;
  std::optional<GLBackend> gl;  // --gl: RenderSpec::gl
  // render --crf, --preset, --max-size: [video] crf, preset, max_size
  std::optional<int> crf;
  std::optional<std::string> preset;
  std::optional<std::uint64_t> maxBytes;
  OverlayFlags overlay;  // --title, --caption, --overlay-corner, --overlay, --no-overlay
};

// Parses the scene, applies and validates the overrides (InputError naming the flag).
SceneSpec loadScene(const std::string& path, const Overrides& o);

}  // namespace partsim
