// renderer.h — draws a Frame offscreen through the scene's camera into a multisampled FBO and
// reads it back as an upright RGBA Image: ground, contact and drop shadows, meshes (cloth),
// opaque box and plane colliders, sphere colliders, particles (lit sphere impostors), drop
// lines, trails, arrows, translucent box and plane colliders. Knows nothing of forces: it
// consumes core/frame.h only. Only the passes a frame needs run, and each pass's GL objects
// (shader programs, buffers) are made the first time it runs; passStats() says which ran and
// for how long.
// Usage: Renderer r(renderSpec, cameraSpec); r.render(frame); r.readback(image);
// or r.submit(frame); ...other work...; r.readback(image);
// One Renderer per thread; its GL context is created in the constructor (gl_context.h).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/frame.h"
#include "core/image.h"
#include "core/view.h"

namespace partsim {

// One pass's record over the renderer's life. `seconds` is CPU time in the pass (uploads and
// submission; on llvmpipe also vertex and geometry shading and binning), measured without any
// extra glFinish; the pixel work of all passes together is the "finish" entry (the glFinish at
// the end of each frame). Making the pass's GL objects is `setupSeconds`, not `seconds`.
struct PassStats {
  std::string name;      // "ground", "shadows", "meshes", "surfaces", "spheres", "particles",
                         // "drop lines", "trails", "arrows", "translucent", "finish"
  long long frames = 0;  // frames in which the pass ran
  double seconds = 0.0;
  double setupSeconds = 0.0;
  bool created = false;  // its shaders and buffers exist (it ran at least once)
};

class Renderer {
 public:
  Renderer(const RenderSpec& spec, const CameraSpec& camera);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Looks through `camera` from the next submit() on (a moving camera: cameraAt() per frame).
  // InputError if it is degenerate (render/camera.h makeCamera).
  void setCamera(const CameraSpec& camera);

  // Draws the frame into the offscreen target (and waits for the GPU to finish). Throws
  // RunError, before drawing anything, if one of the frame's arrays is malformed.
  void render(const Frame& frame);
  // Resolves MSAA and copies the pixels into `out` (resized as needed), row 0 = top. After
  // submit(), waits for the frame first.
  void readback(Image& out);

  // render() without the wait: queues the frame's drawing and returns (glFlush); llvmpipe
  // rasterises it on its own threads while the caller works on other things (simulates the
  // next frame, hands the previous image to the sinks) that do not touch this renderer. The
  // next readback() or waitSubmitted() waits for it. Same pixels as render().
  void submit(const Frame& frame);
  // Waits until the submitted frame is drawn (counted in the "finish" pass); no-op if none is.
  void waitSubmitted();

  // Every pass in drawing order, then "finish"; passes that never ran have frames == 0.
  std::vector<PassStats> passStats() const;

  // What the context is, for the run summary, e.g. "OSMesa 22.3.6, llvmpipe, GL 4.5 core".
  std::string description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace partsim
