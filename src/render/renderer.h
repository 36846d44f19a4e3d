// renderer.h — draws a Frame (particles as lit sphere impostors over a ground plane)
// offscreen through the scene's camera into a multisampled FBO, and reads it back as an
// upright RGBA Image. Knows nothing of forces: it consumes core/frame.h only.
// Usage: Renderer r(renderSpec, cameraSpec); r.render(frame); r.readback(image);
// One Renderer per thread; its GL context is created in the constructor (gl_context.h).
#pragma once

#include <memory>
#include <string>

#include "core/frame.h"
#include "core/image.h"
#include "core/view.h"

namespace partsim {

class Renderer {
 public:
  Renderer(const RenderSpec& spec, const CameraSpec& camera);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Draws the frame into the offscreen target (and waits for the GPU to finish).
  void render(const Frame& frame);
  // Resolves MSAA and copies the pixels into `out` (resized as needed), row 0 = top.
  void readback(Image& out);

  // What the context is, for the run summary, e.g. "OSMesa 22.3.6, llvmpipe, GL 4.5 core".
  std::string description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace partsim
