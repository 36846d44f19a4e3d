// surface_pass.h — draws the shown box and plane colliders of a Frame (Frame::boxes,
// Frame::planes; shaders/surface.*.glsl) as flat, lit faces: a box is its six faces, a plane
// its patch. One instance draws the opaque ones (opacity 1: depth tested and written, like the
// meshes), another the translucent ones after everything opaque (blended over what is behind
// them, far faces first, depth tested but not written, each face's border drawn as a line so a
// glass container's outline shows). Faces are pulled slightly towards the eye (polygon offset)
// so one lying on the ground wins over the ground's checker instead of z-fighting with it.
// Usage: SurfacePass opaque(false), glass(true); opaque.draw(frame, camera, spec);
#pragma once

#include <cstddef>
#include <vector>

#include "core/frame.h"
#include "core/view.h"
#include "render/camera.h"
#include "render/gl_api.h"
#include "render/gl_buffer.h"
#include "render/gl_program.h"

namespace partsim {

// Whether the frame has a box or plane of this kind (translucent: opacity < 1).
bool anySurfaces(const Frame& frame, bool translucent);

// One flat face: the parallelogram corner + s a + t b, s, t in [0, 1].
struct SurfaceFace {
  glm::vec3 corner, a, b;
  glm::vec4 color;  // rgb, opacity
};
// The faces of the frame's boxes (six each, outward normals a x b) and planes (one each) of
// the given kind, in frame order (boxes first).
void collectFaces(const Frame& frame, bool translucent, std::vector<SurfaceFace>& out);

class SurfacePass {
 public:
  explicit SurfacePass(bool translucent);
  ~SurfacePass();
  SurfacePass(const SurfacePass&) = delete;
  SurfacePass& operator=(const SurfacePass&) = delete;

  void draw(const Frame& frame, const Camera& camera, const RenderSpec& spec);
  // Faces drawn by the last draw().
  std::size_t lastFaceCount() const { return faces_.size(); }

 private:
  bool translucent_;
  GLProgram program_;
  GLuint vao_ = 0;
  StreamBuffer vertices_;
  std::vector<SurfaceFace> faces_;
  std::vector<float> interleaved_;
};

}  // namespace partsim
