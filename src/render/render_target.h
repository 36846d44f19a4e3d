// render_target.h — the offscreen target every pass draws into: a multisampled FBO
// (RGBA8 + depth24 renderbuffers) blit-resolved into a single-sample FBO and read back upright.
// With samples == 1 there is no multisampled FBO: passes draw straight into the resolve FBO.
// Usage: RenderTarget t(w, h, 4); t.bindForDrawing(); ...draw...; t.readback(image);
#pragma once

#include <array>
#include <vector>

#include "core/image.h"
#include "render/gl_api.h"

namespace partsim {

// A pixel rectangle: x, y, width, height, in GL's window coordinates (origin bottom left).
// Empty when width or height is <= 0.
using PixelRect = std::array<GLint, 4>;

// The smallest rectangle that holds both (an empty one adds nothing).
PixelRect unite(const PixelRect& a, const PixelRect& b);

class RenderTarget {
 public:
  // Throws RunError naming the framebuffer status if an FBO is incomplete. `samples` is
  // clamped to GL_MAX_SAMPLES; samples() says what was used.
  RenderTarget(int width, int height, int samples);
  ~RenderTarget();
  RenderTarget(const RenderTarget&) = delete;
  RenderTarget& operator=(const RenderTarget&) = delete;

  void bindForDrawing() const;  // binds the draw FBO and sets the viewport
  // Resolves (if multisampled) inside `resolve` and reads all of it as RGBA, row 0 = top. The
  // caller guarantees that outside `resolve` the samples are those of the last resolve.
  void readback(Image& out, const PixelRect& resolve);
  void readback(Image& out) { readback(out, {0, 0, width_, height_}); }

  // The background: saveBackground() keeps a copy of the draw target's colour and depth, every
  // sample (a second FBO of the same size and samples, made on first use);
  // restoreBackground(r) puts it back into the draw target inside r (where the caller drew
  // since: elsewhere the target still holds it) and leaves that bound for drawing. Both are
  // same-size, same-format, same-samples blits, which copy the samples exactly.
  void saveBackground();
  void restoreBackground(const PixelRect& r);

  int width() const { return width_; }
  int height() const { return height_; }
  int samples() const { return samples_; }
  // GL_MESA_pack_invert is used: glReadPixels returns the rows top-first (no flip copy).
  bool packInvert() const { return packInvert_; }

 private:
  GLuint drawFbo() const { return samples_ > 1 ? msaaFbo_ : resolveFbo_; }
  void copy(GLuint from, GLuint to, const PixelRect& r) const;
  // r clamped to the target: x0, y0, x1, y1.
  std::array<GLint, 4> clamped(const PixelRect& r) const;

  int width_;
  int height_;
  int samples_;
  bool packInvert_ = false;
  GLuint msaaFbo_ = 0;  // 0 when samples_ == 1
  GLuint msaaColor_ = 0;
  GLuint msaaDepth_ = 0;
  GLuint resolveFbo_ = 0;
  GLuint resolveColor_ = 0;
  GLuint resolveDepth_ = 0;   // only when it is also the draw target (samples_ == 1)
  GLuint backgroundFbo_ = 0;  // saveBackground's copy, 0 until the first save
  GLuint backgroundColor_ = 0;
  GLuint backgroundDepth_ = 0;
  std::vector<unsigned char> row_;  // one row, for flipping in place (without pack_invert)
};

}  // namespace partsim
