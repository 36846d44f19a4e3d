// osmesa_context.cpp — the OSMesa backend of createGLContext() (--gl osmesa, the default): a
// GL core context in software (llvmpipe), current on a 1x1 buffer it owns. Every pass draws
// into FBOs, so the OSMesa buffer is never drawn to or read. libOSMesa is opened with dlopen
// on first use, so a build or a machine without it (Mesa 25.1 removed OSMesa) still runs
// --gl egl. The few declarations below are OSMesa's ABI, from Mesa's include/GL/osmesa.h
// (unchanged since OSMesa 11), so that its -dev package is not needed to build.
#include <string>

#include "core/error.h"
#include "render/gl_api.h"
#include "render/gl_context.h"
#include "render/shared_library.h"

namespace partsim {
namespace {

// From GL/osmesa.h.
using OSMesaContext = struct osmesa_context*;
using OSMesaProc = void (*)();
constexpr int kOSMesaFormat = 0x22, kOSMesaDepthBits = 0x30, kOSMesaStencilBits = 0x31,
              kOSMesaAccumBits = 0x32, kOSMesaProfile = 0x33, kOSMesaCoreProfile = 0x34,
              kOSMesaContextMajorVersion = 0x36, kOSMesaContextMinorVersion = 0x37;
constexpr int kOSMesaRGBA = GL_RGBA;

struct OSMesaApi {
  SharedLibrary lib;
  OSMesaContext (*createContextAttribs)(const int*, OSMesaContext) = nullptr;
  void (*destroyContext)(OSMesaContext) = nullptr;
  GLboolean (*makeCurrent)(OSMesaContext, void*, GLenum, GLsizei, GLsizei) = nullptr;
  OSMesaContext (*getCurrentContext)() = nullptr;
  OSMesaProc (*getProcAddress)(const char*) = nullptr;

  OSMesaApi() : lib(SharedLibrary::open({"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"})) {
    using CreateFn = decltype(createContextAttribs);
    createContextAttribs = lib.symbol<CreateFn>("OSMesaCreateContextAttribs");
    destroyContext = lib.symbol<decltype(destroyContext)>("OSMesaDestroyContext");
    makeCurrent = lib.symbol<decltype(makeCurrent)>("OSMesaMakeCurrent");
    getCurrentContext = lib.symbol<decltype(getCurrentContext)>("OSMesaGetCurrentContext");
    getProcAddress = lib.symbol<decltype(getProcAddress)>("OSMesaGetProcAddress");
  }

  bool complete() const {
    return createContextAttribs && destroyContext && makeCurrent && getCurrentContext &&
           getProcAddress;
  }
};

const OSMesaApi& osmesa() {
  static const OSMesaApi api;  // opened once, thread-safe
  if (!api.lib.ok()) {
    throw RunError(
        "--gl osmesa: libOSMesa could not be loaded (" + api.lib.error() +
        "); install Debian's libosmesa6, or use --gl egl (Mesa 25.1 and later ship no OSMesa)");
  }
  if (!api.complete()) {
    throw RunError("--gl osmesa: " + api.lib.name() +
                   " lacks OSMesaCreateContextAttribs/OSMesaGetProcAddress (Mesa older than "
                   "11?); use --gl egl");
  }
  return api;
}

class OSMesaContextImpl final : public GLContext {
 public:
  OSMesaContextImpl() : GLContext(GLBackend::OSMesa), api_(osmesa()) {
    // Asking for 3.3 core gets the newest core version Mesa has (4.5 with llvmpipe).
    const int attribs[] = {kOSMesaFormat,
                           kOSMesaRGBA,
                           kOSMesaDepthBits,
                           0,
                           kOSMesaStencilBits,
                           0,
                           kOSMesaAccumBits,
                           0,
                           kOSMesaProfile,
                           kOSMesaCoreProfile,
                           kOSMesaContextMajorVersion,
                           3,
                           kOSMesaContextMinorVersion,
                           3,
                           0};
    context_ = api_.createContextAttribs(attribs, nullptr);
    if (!context_) {
      throw RunError(
          "--gl osmesa: OSMesa could not create an OpenGL 3.3 core-profile context "
          "(OSMesaCreateContextAttribs returned NULL; is Mesa's libOSMesa built with gallium "
          "llvmpipe/softpipe?); try --gl egl");
    }
    makeCurrentNative();
    // "OSMesa 22.3.6": Mesa's version, from GL_VERSION "4.5 (Core Profile) Mesa 22.3.6".
    std::string head = "OSMesa";
    const auto getString = reinterpret_cast<PFNGLGETSTRINGPROC>(api_.getProcAddress("glGetString"));
    const auto* version =
        getString ? reinterpret_cast<const char*>(getString(GL_VERSION)) : nullptr;
    if (const std::string v = version ? version : ""; v.find("Mesa ") != std::string::npos) {
      head.append(1, ' ').append(v, v.find("Mesa ") + 5, std::string::npos);
    }
    finishSetup(api_.getProcAddress, head, "osmesa");
  }

  ~OSMesaContextImpl() override {
    if (api_.getCurrentContext() == context_) api_.makeCurrent(nullptr, nullptr, 0, 0, 0);
    api_.destroyContext(context_);
  }

  OSMesaContextImpl(const OSMesaContextImpl&) = delete;
  OSMesaContextImpl& operator=(const OSMesaContextImpl&) = delete;

 protected:
  void makeCurrentNative() override {
    if (!api_.makeCurrent(context_, buffer_, GL_UNSIGNED_BYTE, 1, 1)) {
      throw RunError("OSMesaMakeCurrent failed for the renderer's context");
    }
  }
  bool isCurrentNative() const override { return api_.getCurrentContext() == context_; }
  void releaseNative() override { api_.makeCurrent(nullptr, nullptr, 0, 0, 0); }

 private:
  const OSMesaApi& api_;
  OSMesaContext context_ = nullptr;
  unsigned char buffer_[4] = {};  // the 1x1 RGBA surface; never drawn to
};

}  // namespace

std::unique_ptr<GLContext> createOSMesaContext() { return std::make_unique<OSMesaContextImpl>(); }

}  // namespace partsim
