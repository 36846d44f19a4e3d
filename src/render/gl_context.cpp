// gl_context.cpp — the backend-independent part of GLContext: the GL function table (loaded
// through the backend's GetProcAddress), the per-thread current table, the description, and
// the --gl names. The backends are osmesa_context.cpp and egl_context.cpp.
#include "render/gl_context.h"

#include <array>
#include <cstdio>
#include <utility>

#include "core/error.h"
#include "core/malloc_policy.h"
#include "render/gl_api.h"

namespace partsim {

namespace gl {
constinit thread_local const Functions* current = nullptr;
}  // namespace gl

namespace {

// The GLContext whose table `gl::current` is on this thread.
constinit thread_local const GLContext* currentContext = nullptr;

constexpr std::array<std::pair<GLBackend, std::string_view>, 4> kNames = {{
    {GLBackend::OSMesa, "osmesa"},
    {GLBackend::EGL, "egl"},
    {GLBackend::EGLDevice, "egl-device"},
    {GLBackend::EGLSurfaceless, "egl-surfaceless"},
}};

std::string glString(GLenum name) {
  const auto* s = reinterpret_cast<const char*>(glGetString(name));
  return s ? s : "?";
}

}  // namespace

GLContext::GLContext(GLBackend requested)
    : requested_(requested), functions_(std::make_unique<gl::Functions>()) {}

GLContext::~GLContext() {
  if (currentContext == this) {
    currentContext = nullptr;
    gl::current = nullptr;
  }
}

void GLContext::makeCurrent() {
  if (currentContext == this && isCurrentNative()) return;
  makeCurrentNative();
  currentContext = this;
  gl::current = functions_.get();
}

void GLContext::release() {
  if (!isCurrentNative()) return;
  releaseNative();
  if (currentContext == this) {
    currentContext = nullptr;
    gl::current = nullptr;
  }
}

void GLContext::finishSetup(GetProc getProc, const std::string& head, const std::string& platform) {
  gl::Functions& f = *functions_;
  std::string missing;
#define PARTSIM_GL_LOAD(version, type, name)                           \
  f.name = reinterpret_cast<type>(getProc("gl" #name));                \
  if (!f.name && (version) <= gl::kRequiredVersion) {                  \
    missing += (missing.empty() ? "gl" : ", gl") + std::string(#name); \
  }
  PARTSIM_GL_FUNCTIONS(PARTSIM_GL_LOAD)
#undef PARTSIM_GL_LOAD
  if (!missing.empty()) {
    throw RunError(platform + ": the GL library has no " + missing +
                   " (partsim needs OpenGL 3.3 core)");
  }
  currentContext = this;
  gl::current = functions_.get();

  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  const std::string version = glString(GL_VERSION);  // e.g. "4.5 (Core Profile) Mesa 22.3.6"
  renderer_ = glString(GL_RENDERER);
  if (major * 10 + minor < gl::kRequiredVersion) {
    throw RunError(platform + ": got an OpenGL " + version + " context on " + renderer_ +
                   " (partsim needs 3.3 core)");
  }
  platform_ = platform;
  description_ = head + ", " + renderer_ + ", GL " + version;
}

std::unique_ptr<GLContext> createGLContext(GLBackend backend) {
  keepFreedMemory();  // core/malloc_policy.h: llvmpipe scratch and frame buffers
  if (backend == GLBackend::OSMesa) return createOSMesaContext();
  return createEGLContext(backend);
}

std::string_view glBackendName(GLBackend backend) {
  for (const auto& [b, name] : kNames)
    if (b == backend) return name;
  return "?";
}

std::optional<GLBackend> parseGLBackend(std::string_view name) {
  for (const auto& [b, n] : kNames)
    if (n == name) return b;
  return std::nullopt;
}

std::vector<std::string_view> glBackendNames() {
  std::vector<std::string_view> names;
  for (const auto& entry : kNames) names.push_back(entry.second);
  return names;
}

}  // namespace partsim
