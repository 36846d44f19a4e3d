// ground_pass.h — the checkered ground square (shaders/ground.*.glsl) in the plane
// y = spec.groundHeight, centred below the camera target, faded into the background at its edge.
// Usage: GroundPass pass; pass.draw(camera, spec);  // target already bound; no-op if !spec.ground
#pragma once

#include "core/view.h"
#include "render/camera.h"
#include "render/gl_api.h"
#include "render/gl_program.h"

namespace partsim {

class GroundPass {
 public:
  GroundPass();
  ~GroundPass();
  GroundPass(const GroundPass&) = delete;
  GroundPass& operator=(const GroundPass&) = delete;

  void draw(const Camera& camera, const RenderSpec& spec);

 private:
  GLProgram program_;
  GLuint vao_ = 0;  // empty: the vertices come from gl_VertexID
};

}  // namespace partsim
