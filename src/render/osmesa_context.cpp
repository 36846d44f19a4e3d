// osmesa_context.cpp — the OSMesa backend of createGLContext(): a GL core context in
// software (llvmpipe), current on a 1x1 buffer it owns. Every pass draws into FBOs, so the
// OSMesa buffer is never drawn to or read. An EGL backend replaces this file alone.
#include <GL/osmesa.h>
#include <malloc.h>

#include <array>
#include <mutex>
#include <string>

#include "core/error.h"
#include "render/gl_api.h"
#include "render/gl_context.h"

namespace partsim {
namespace {

// PLATFORM.md: glibc hands llvmpipe's per-frame scratch memory back to the OS, and every frame
// pays the page faults again; a high trim threshold halves the frame time and changes no pixel.
void keepScratchMemory() {
  static std::once_flag once;
  std::call_once(once, [] { mallopt(M_TRIM_THRESHOLD, 1 << 30); });
}

std::string glString(GLenum name) {
  const auto* s = reinterpret_cast<const char*>(glGetString(name));
  return s ? s : "?";
}

class OSMesaContextImpl final : public GLContext {
 public:
  OSMesaContextImpl() {
    keepScratchMemory();
    // Asking for 3.3 core gets the newest core version Mesa has (4.5 with llvmpipe).
    const std::array<int, 15> attribs = {OSMESA_FORMAT,
                                         OSMESA_RGBA,
                                         OSMESA_DEPTH_BITS,
                                         0,
                                         OSMESA_STENCIL_BITS,
                                         0,
                                         OSMESA_ACCUM_BITS,
                                         0,
                                         OSMESA_PROFILE,
                                         OSMESA_CORE_PROFILE,
                                         OSMESA_CONTEXT_MAJOR_VERSION,
                                         3,
                                         OSMESA_CONTEXT_MINOR_VERSION,
                                         3,
                                         0};
    context_ = OSMesaCreateContextAttribs(attribs.data(), nullptr);
    if (!context_) {
      throw RunError(
          "OSMesa could not create an OpenGL 3.3 core-profile context "
          "(OSMesaCreateContextAttribs returned NULL; is Mesa's libOSMesa built with gallium "
          "llvmpipe/softpipe?)");
    }
    makeCurrent();
    description_ = describe();
  }

  ~OSMesaContextImpl() override {
    if (OSMesaGetCurrentContext() == context_) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    OSMesaDestroyContext(context_);
  }

  OSMesaContextImpl(const OSMesaContextImpl&) = delete;
  OSMesaContextImpl& operator=(const OSMesaContextImpl&) = delete;

  void makeCurrent() override {
    if (OSMesaGetCurrentContext() == context_) return;
    if (!OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, 1, 1)) {
      throw RunError("OSMesaMakeCurrent failed for the renderer's context");
    }
  }

  std::string description() const override { return description_; }

 private:
  std::string describe() const {
    const std::string version = glString(GL_VERSION);  // e.g. "4.5 (Core Profile) Mesa 22.3.6"
    std::string text = "OSMesa";
    if (const auto at = version.find("Mesa "); at != std::string::npos) {
      text.append(1, ' ').append(version, at + 5, std::string::npos);
    }
    text.append(", ").append(glString(GL_RENDERER)).append(", GL ").append(version);
    return text;
  }

  OSMesaContext context_ = nullptr;
  std::array<unsigned char, 4> buffer_{};  // the 1x1 RGBA surface; never drawn to
  std::string description_;
};

}  // namespace

std::unique_ptr<GLContext> createGLContext() { return std::make_unique<OSMesaContextImpl>(); }

}  // namespace partsim
