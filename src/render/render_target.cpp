// render_target.cpp — FBO set-up, MSAA resolve and read-back.
#include "render/render_target.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <string>

#include "core/error.h"
#include "render/gl_program.h"

namespace partsim {
namespace {

GLuint makeRenderbuffer(GLenum format, int samples, int width, int height) {
  GLuint rb = 0;
  glGenRenderbuffers(1, &rb);
  glBindRenderbuffer(GL_RENDERBUFFER, rb);
  if (samples > 1) {
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, format, width, height);
  } else {
    glRenderbufferStorage(GL_RENDERBUFFER, format, width, height);
  }
  glBindRenderbuffer(GL_RENDERBUFFER, 0);
  return rb;
}

void checkComplete(const char* which, int width, int height, int samples) {
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    throw RunError(std::string("render target: the ") + which + " framebuffer (" +
                   std::to_string(width) + "x" + std::to_string(height) + ", " +
                   std::to_string(samples) + " samples) is incomplete: " + glEnumName(status));
  }
}

// GL_MESA_pack_invert (Mesa: OSMesa and EGL): glReadPixels writes the rows top-first.
constexpr GLenum kPackInvertMesa = 0x8758;  // GL_PACK_INVERT_MESA

// The extension is there and PARTSIM_GL_PACK_INVERT is not "0" (A/B runs; the test that both
// ways give the same image).
bool packInvertWanted() {
  const char* env = std::getenv("PARTSIM_GL_PACK_INVERT");
  if (env != nullptr && std::strcmp(env, "0") == 0) return false;
  GLint n = 0;
  glGetIntegerv(GL_NUM_EXTENSIONS, &n);
  for (GLint i = 0; i < n; ++i) {
    const auto* name = reinterpret_cast<const char*>(glGetStringi(GL_EXTENSIONS, i));
    if (name != nullptr && std::strcmp(name, "GL_MESA_pack_invert") == 0) return true;
  }
  return false;
}

}  // namespace

PixelRect unite(const PixelRect& a, const PixelRect& b) {
  if (a[2] <= 0 || a[3] <= 0) return b;
  if (b[2] <= 0 || b[3] <= 0) return a;
  const GLint x0 = std::min(a[0], b[0]), y0 = std::min(a[1], b[1]);
  const GLint x1 = std::max(a[0] + a[2], b[0] + b[2]), y1 = std::max(a[1] + a[3], b[1] + b[3]);
  return {x0, y0, x1 - x0, y1 - y0};
}

RenderTarget::RenderTarget(int width, int height, int samples)
    : width_(width), height_(height), samples_(1) {
  GLint maxSize = 0, maxSamples = 1;
  GLint maxViewport[2] = {0, 0};
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &maxSize);
  glGetIntegerv(GL_MAX_VIEWPORT_DIMS, maxViewport);
  glGetIntegerv(GL_MAX_SAMPLES, &maxSamples);
  const int limit = std::min({maxSize, maxViewport[0], maxViewport[1]});
  if (width <= 0 || height <= 0 || width > limit || height > limit) {
    throw InputError("render: image size " + std::to_string(width) + "x" + std::to_string(height) +
                     " is outside what this GL supports (1.." + std::to_string(limit) +
                     " per side)");
  }
  samples_ = std::clamp(samples, 1, std::max(1, static_cast<int>(maxSamples)));
  packInvert_ = packInvertWanted();

  glGenFramebuffers(1, &resolveFbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, resolveFbo_);
  resolveColor_ = makeRenderbuffer(GL_RGBA8, 1, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, resolveColor_);
  if (samples_ == 1) {
    resolveDepth_ = makeRenderbuffer(GL_DEPTH_COMPONENT24, 1, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, resolveDepth_);
  }
  checkComplete("single-sample", width, height, 1);

  if (samples_ > 1) {
    glGenFramebuffers(1, &msaaFbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, msaaFbo_);
    msaaColor_ = makeRenderbuffer(GL_RGBA8, samples_, width, height);
    msaaDepth_ = makeRenderbuffer(GL_DEPTH_COMPONENT24, samples_, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaaColor_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msaaDepth_);
    checkComplete("multisampled", width, height, samples_);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  checkGLError("creating the render target");
  if (!packInvert_) row_.resize(static_cast<std::size_t>(width) * 4);
}

RenderTarget::~RenderTarget() {
  const GLuint fbos[] = {msaaFbo_, resolveFbo_, backgroundFbo_};
  const GLuint rbs[] = {msaaColor_,    msaaDepth_,       resolveColor_,
                        resolveDepth_, backgroundColor_, backgroundDepth_};
  glDeleteFramebuffers(3, fbos);  // zero names are ignored
  glDeleteRenderbuffers(6, rbs);
}

void RenderTarget::bindForDrawing() const {
  glBindFramebuffer(GL_FRAMEBUFFER, drawFbo());
  glViewport(0, 0, width_, height_);
}

// Colour and depth, every sample, inside r: with equal sizes, formats and sample counts a blit
// is a copy (no filtering, no resolve; on llvmpipe a memcpy of r's rows of every sample, on the
// calling thread). The scissor test would clip it: off.
std::array<GLint, 4> RenderTarget::clamped(const PixelRect& r) const {
  const GLint x0 = std::clamp(r[0], 0, width_), y0 = std::clamp(r[1], 0, height_);
  return {x0, y0, std::clamp(r[0] + r[2], x0, width_), std::clamp(r[1] + r[3], y0, height_)};
}

void RenderTarget::copy(GLuint from, GLuint to, const PixelRect& r) const {
  const auto [x0, y0, x1, y1] = clamped(r);
  if (x1 == x0 || y1 == y0) return;
  glDisable(GL_SCISSOR_TEST);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, from);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, to);
  glBlitFramebuffer(x0, y0, x1, y1, x0, y0, x1, y1, GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT,
                    GL_NEAREST);
  checkGLError("copying the background (glBlitFramebuffer)");
}

void RenderTarget::saveBackground() {
  if (backgroundFbo_ == 0) {
    glGenFramebuffers(1, &backgroundFbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, backgroundFbo_);
    backgroundColor_ = makeRenderbuffer(GL_RGBA8, samples_, width_, height_);
    backgroundDepth_ = makeRenderbuffer(GL_DEPTH_COMPONENT24, samples_, width_, height_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                              backgroundColor_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                              backgroundDepth_);
    checkComplete("background", width_, height_, samples_);
  }
  copy(drawFbo(), backgroundFbo_, {0, 0, width_, height_});
  bindForDrawing();
}

void RenderTarget::restoreBackground(const PixelRect& r) {
  copy(backgroundFbo_, drawFbo(), r);
  bindForDrawing();
}

// The resolve is a full-screen draw of Mesa's resolve shader (the mean of a pixel's samples)
// confined to `resolve`: each pixel's result depends on its own samples only, so resolving a
// part gives the bits a whole resolve gives there.
void RenderTarget::readback(Image& out, const PixelRect& resolve) {
  const auto [x0, y0, x1, y1] = clamped(resolve);
  if (samples_ > 1 && x1 > x0 && y1 > y0) {
    glDisable(GL_SCISSOR_TEST);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, msaaFbo_);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolveFbo_);
    glBlitFramebuffer(x0, y0, x1, y1, x0, y0, x1, y1, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    checkGLError("resolving MSAA (glBlitFramebuffer)");
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, resolveFbo_);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  const std::size_t stride = static_cast<std::size_t>(width_) * 4;
  if (out.width != width_ || out.height != height_ || out.rgba.size() != stride * height_) {
    out = Image(width_, height_);
  }
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glPixelStorei(GL_PACK_ROW_LENGTH, 0);
  // GL's row 0 is the bottom; Image's is the top. With GL_MESA_pack_invert glReadPixels
  // writes them top-first; otherwise the rows are swapped in place after the read.
  if (packInvert_) glPixelStorei(kPackInvertMesa, GL_TRUE);
  glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, out.rgba.data());
  if (packInvert_) glPixelStorei(kPackInvertMesa, GL_FALSE);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  checkGLError("reading pixels back (glReadPixels)");
  if (packInvert_) return;

  for (int top = 0, bottom = height_ - 1; top < bottom; ++top, --bottom) {
    unsigned char* a = out.rgba.data() + stride * static_cast<std::size_t>(top);
    unsigned char* b = out.rgba.data() + stride * static_cast<std::size_t>(bottom);
    std::memcpy(row_.data(), a, stride);
    std::memcpy(a, b, stride);
    std::memcpy(b, row_.data(), stride);
  }
}

}  // namespace partsim
