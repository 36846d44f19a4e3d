// trail_pass.h — draws a Frame's trails (polylines through recent positions) as camera-facing
// ribbons of constant pixel width, expanded from each segment by a geometry shader
// (shaders/trail.*.glsl) with mitred joins, so consecutive segments neither overlap nor gap.
// Alpha fades from 0 at a trail's oldest point to 1 at its newest; ribbons are blended over
// the scene in the frame's order (depth tested, never written) and edge-antialiased.
// Usage: TrailPass pass; pass.draw(frame, camera, spec);  // after the opaque passes
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/frame.h"
#include "core/view.h"
#include "render/camera.h"
#include "render/gl_api.h"
#include "render/gl_buffer.h"
#include "render/gl_program.h"

namespace partsim {

// Throws RunError naming the frame and the trail set if its arrays are malformed (points not
// xyz triples, a colour count that differs, offsets not 0 .. point count non-decreasing).
void validateTrails(const Frame& frame);

class TrailPass {
 public:
  TrailPass();
  ~TrailPass();
  TrailPass(const TrailPass&) = delete;
  TrailPass& operator=(const TrailPass&) = delete;

  void draw(const Frame& frame, const Camera& camera, const RenderSpec& spec) {
    drawSets(frame.trails, camera, spec);
  }
  // Any trail sets (the arrows' lines: render/arrow_lines.h), drawn as the frame's are.
  void drawSets(const std::vector<TrailDraw>& sets, const Camera& camera, const RenderSpec& spec);

 private:
  GLProgram program_;
  GLuint vao_ = 0;
  StreamBuffer points_;  // xyz per point, all trail sets one after the other
  StreamBuffer colors_;  // rgba per point (alpha from the point's place in its trail)
  StreamBuffer indices_;
  std::vector<float> rgba_;
  std::vector<std::uint32_t> strip_;     // line strips with adjacency, separated by restarts
  std::vector<std::size_t> firstIndex_;  // per trail set, into strip_, and one past the end
};

}  // namespace partsim
