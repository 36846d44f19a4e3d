// gl_context.h — an OpenGL 3.3+ core context that is current on the calling thread.
// createGLContext() is the ONE place a context is made; each backend lives in its own .cpp
// (osmesa_context.cpp, egl_context.cpp) and is loaded with dlopen when first used, so partsim
// links no GL library and runs where only one of them is installed. Drawing always targets
// FBOs, so the context's own surface is tiny (OSMesa) or absent (EGL).
// Usage: auto ctx = createGLContext(GLBackend::EGL); ... ctx->makeCurrent() before GL calls on
// another thread. An EGL context is current on one thread at a time (EGL's rule): to move it,
// call release() on the thread that has it first. OSMesa has no such rule.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/view.h"

namespace partsim {

namespace gl {
struct Functions;
}

class GLContext {
 public:
  virtual ~GLContext();
  GLContext(const GLContext&) = delete;
  GLContext& operator=(const GLContext&) = delete;

  // Makes this context current on the calling thread (cheap when it already is) and points the
  // gl* calls of this thread at its functions.
  void makeCurrent();
  // Makes no context current on the calling thread (if this one is).
  void release();

  // The backend asked for and what the context is: e.g. "OSMesa 22.3.6, llvmpipe (LLVM 15.0.6,
  // 256 bits), GL 4.5 (Core Profile) Mesa 22.3.6" or "EGL 1.5 surfaceless (Mesa Project),
  // llvmpipe (...), GL 4.5 ...".
  GLBackend requested() const { return requested_; }
  const std::string& description() const { return description_; }
  const std::string& glRenderer() const { return renderer_; }  // GL_RENDERER
  const std::string& platform() const { return platform_; }    // "osmesa", "egl surfaceless", ...

 protected:
  using Proc = void (*)();
  using GetProc = Proc (*)(const char*);

  explicit GLContext(GLBackend requested);
  // Called by the backend's constructor once its context is current: loads the GL functions
  // through `getProc`, checks the GL version and builds the description, whose first part is
  // `head` (e.g. "OSMesa 22.3.6"). `platform` is the short name for platform().
  void finishSetup(GetProc getProc, const std::string& head, const std::string& platform);

  virtual void makeCurrentNative() = 0;
  virtual bool isCurrentNative() const = 0;
  virtual void releaseNative() = 0;

 private:
  GLBackend requested_;
  std::unique_ptr<gl::Functions> functions_;
  std::string description_, renderer_, platform_;
};

// Creates a GL 3.3 (or newer) core-profile context of the given backend and makes it current
// on this thread. Throws RunError naming what is missing (a library, a platform, a device)
// if the backend cannot create one.
std::unique_ptr<GLContext> createGLContext(GLBackend backend = GLBackend::OSMesa);

// The --gl names: "osmesa", "egl", "egl-device", "egl-surfaceless".
std::string_view glBackendName(GLBackend backend);
std::optional<GLBackend> parseGLBackend(std::string_view name);
std::vector<std::string_view> glBackendNames();

// The backends (each in its own file).
std::unique_ptr<GLContext> createOSMesaContext();
std::unique_ptr<GLContext> createEGLContext(GLBackend backend);

}  // namespace partsim
