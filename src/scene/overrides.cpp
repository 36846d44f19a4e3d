#include "scene/overrides.h"

namespace partsim {

SceneSpec loadScene(const std::string& path, const Overrides& o) {
  SceneSpec s = parseScene(path);
  if (o.width) s.render.width = *o.width;
  if (o.height) s.render.height = *o.height;
  if (o.fps) s.fps = *o.fps;
  if (o.duration) s.duration = *o.duration;
  if (o.dt) s.dt = *o.dt;
  if (o.integrator) s.integrator = *o.integrator;
  if (o.seed) s.seed = *o.seed;
  if (o.gl) s.render.gl = *o.gl;
  if (o.crf) s.video.crf = *o.crf;
  if (o.preset) s.video.preset = *o.preset;
  if (o.maxBytes) s.video.maxBytes = *o.maxBytes;
  applyOverlayFlags(s.overlay, o.overlay);
  s.overlayFlags = o.overlay;
  validateOverrides(s);
  return s;
}

}  // namespace partsim
