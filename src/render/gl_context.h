// gl_context.h — an OpenGL 3.3+ core context that is current on the calling thread.
// createGLContext() is the ONE place a context is made; the backend (OSMesa now, EGL later)
// lives in its own .cpp. Drawing always targets FBOs, so the context's own surface is tiny.
// Usage: auto ctx = createGLContext(); ... ctx->makeCurrent() before GL calls on another thread.
#pragma once

#include <memory>
#include <string>

namespace partsim {

class GLContext {
 public:
  virtual ~GLContext();
  // Makes this context current on the calling thread (cheap when it already is).
  virtual void makeCurrent() = 0;
  // What the context is, e.g. "OSMesa 22.3.6, llvmpipe (LLVM 15.0.6, 256 bits), GL 4.5 ...".
  virtual std::string description() const = 0;
};

// Creates a GL 3.3 (or newer) core-profile context and makes it current on this thread.
// Throws RunError with the reason if the backend cannot create one.
std::unique_ptr<GLContext> createGLContext();

}  // namespace partsim
