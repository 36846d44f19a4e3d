// egl_context.cpp — the EGL backend of createGLContext() (--gl egl | egl-device |
// egl-surfaceless): a GL 3.3+ core context with no surface at all (EGL_KHR_surfaceless_context;
// a 1x1 pbuffer where that is missing), on
//   * a device (EGL_EXT_platform_device): a GPU where the machine has one (NVIDIA's driver,
//     Mesa on /dev/dri), or Mesa's software device (llvmpipe) for egl-device;
//   * Mesa's surfaceless platform (EGL_MESA_platform_surfaceless): a render node if there is
//     one, else llvmpipe in software. Needs no display server and no /dev/dri.
// `egl` tries the GPU devices, then surfaceless. libEGL (glvnd's dispatcher, which picks the
// vendor library: Mesa, NVIDIA) is opened with dlopen on first use; GL functions come from
// eglGetProcAddress (EGL_KHR_get_all_proc_addresses), never from linking libOpenGL.
#define EGL_EGL_PROTOTYPES 0  // every EGL call goes through the pointers below
#define EGL_NO_X11 1          // eglplatform.h: no Xlib.h (its None, Bool, Status macros)
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdio>
#include <string>
#include <vector>

#include "core/error.h"
#include "render/gl_context.h"
#include "render/shared_library.h"

namespace partsim {
namespace {

struct EGLApi {
  SharedLibrary lib;
  PFNEGLGETPROCADDRESSPROC getProcAddress = nullptr;
  PFNEGLGETERRORPROC getError = nullptr;
  PFNEGLQUERYSTRINGPROC queryString = nullptr;
  PFNEGLGETPLATFORMDISPLAYPROC getPlatformDisplay = nullptr;
  PFNEGLINITIALIZEPROC initialize = nullptr;
  PFNEGLBINDAPIPROC bindAPI = nullptr;
  PFNEGLCHOOSECONFIGPROC chooseConfig = nullptr;
  PFNEGLCREATECONTEXTPROC createContext = nullptr;
  PFNEGLDESTROYCONTEXTPROC destroyContext = nullptr;
  PFNEGLCREATEPBUFFERSURFACEPROC createPbufferSurface = nullptr;
  PFNEGLDESTROYSURFACEPROC destroySurface = nullptr;
  PFNEGLMAKECURRENTPROC makeCurrent = nullptr;
  PFNEGLGETCURRENTCONTEXTPROC getCurrentContext = nullptr;
  PFNEGLQUERYDEVICESEXTPROC queryDevices = nullptr;            // EGL_EXT_device_enumeration
  PFNEGLQUERYDEVICESTRINGEXTPROC queryDeviceString = nullptr;  // EGL_EXT_device_query
  std::string clientExtensions;

  EGLApi() : lib(SharedLibrary::open({"libEGL.so.1", "libEGL.so"})) {
    getProcAddress = lib.symbol<PFNEGLGETPROCADDRESSPROC>("eglGetProcAddress");
    getError = lib.symbol<PFNEGLGETERRORPROC>("eglGetError");
    queryString = lib.symbol<PFNEGLQUERYSTRINGPROC>("eglQueryString");
    getPlatformDisplay = lib.symbol<PFNEGLGETPLATFORMDISPLAYPROC>("eglGetPlatformDisplay");
    initialize = lib.symbol<PFNEGLINITIALIZEPROC>("eglInitialize");
    bindAPI = lib.symbol<PFNEGLBINDAPIPROC>("eglBindAPI");
    chooseConfig = lib.symbol<PFNEGLCHOOSECONFIGPROC>("eglChooseConfig");
    createContext = lib.symbol<PFNEGLCREATECONTEXTPROC>("eglCreateContext");
    destroyContext = lib.symbol<PFNEGLDESTROYCONTEXTPROC>("eglDestroyContext");
    createPbufferSurface = lib.symbol<PFNEGLCREATEPBUFFERSURFACEPROC>("eglCreatePbufferSurface");
    destroySurface = lib.symbol<PFNEGLDESTROYSURFACEPROC>("eglDestroySurface");
    makeCurrent = lib.symbol<PFNEGLMAKECURRENTPROC>("eglMakeCurrent");
    getCurrentContext = lib.symbol<PFNEGLGETCURRENTCONTEXTPROC>("eglGetCurrentContext");
    if (!complete()) return;
    const char* ext = queryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    clientExtensions = ext ? ext : "";
    if (hasClient("EGL_EXT_device_enumeration") && hasClient("EGL_EXT_device_query")) {
      queryDevices =
          reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(getProcAddress("eglQueryDevicesEXT"));
      queryDeviceString = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
          getProcAddress("eglQueryDeviceStringEXT"));
    }
  }

  bool complete() const {
    return getProcAddress && getError && queryString && getPlatformDisplay && initialize &&
           bindAPI && chooseConfig && createContext && destroyContext && createPbufferSurface &&
           destroySurface && makeCurrent && getCurrentContext;
  }
  bool hasClient(const std::string& name) const { return hasWord(clientExtensions, name); }

  static bool hasWord(const std::string& list, const std::string& word) {
    for (std::size_t at = list.find(word); at != std::string::npos; at = list.find(word, at + 1)) {
      const bool startOk = at == 0 || list[at - 1] == ' ';
      const bool endOk = at + word.size() == list.size() || list[at + word.size()] == ' ';
      if (startOk && endOk) return true;
    }
    return false;
  }

  std::string lastError() const {
    const EGLint e = getError();
    const char* name = "unknown EGL error";
    switch (e) {
      case EGL_SUCCESS:
        name = "EGL_SUCCESS";
        break;
      case EGL_NOT_INITIALIZED:
        name = "EGL_NOT_INITIALIZED";
        break;
      case EGL_BAD_ACCESS:
        name = "EGL_BAD_ACCESS";
        break;
      case EGL_BAD_ALLOC:
        name = "EGL_BAD_ALLOC";
        break;
      case EGL_BAD_ATTRIBUTE:
        name = "EGL_BAD_ATTRIBUTE";
        break;
      case EGL_BAD_CONFIG:
        name = "EGL_BAD_CONFIG";
        break;
      case EGL_BAD_CONTEXT:
        name = "EGL_BAD_CONTEXT";
        break;
      case EGL_BAD_DISPLAY:
        name = "EGL_BAD_DISPLAY";
        break;
      case EGL_BAD_MATCH:
        name = "EGL_BAD_MATCH";
        break;
      case EGL_BAD_PARAMETER:
        name = "EGL_BAD_PARAMETER";
        break;
      case EGL_BAD_SURFACE:
        name = "EGL_BAD_SURFACE";
        break;
      default:
        break;
    }
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", static_cast<unsigned>(e));
    return std::string(name) + " (" + code + ")";
  }
};

const EGLApi& egl(std::string_view flag) {
  static const EGLApi api;  // opened once, thread-safe
  if (!api.lib.ok()) {
    throw RunError("--gl " + std::string(flag) + ": libEGL could not be loaded (" +
                   api.lib.error() +
                   "); install Debian's libegl1 and libegl-mesa0 (and libgl1-mesa-dri for "
                   "llvmpipe), or use --gl osmesa");
  }
  if (!api.complete()) {
    throw RunError("--gl " + std::string(flag) + ": " + api.lib.name() +
                   " is not EGL 1.5 (no eglGetPlatformDisplay); use --gl osmesa");
  }
  return api;
}

// One EGL device as EGL_EXT_device_query describes it.
struct Device {
  EGLDeviceEXT handle = EGL_NO_DEVICE_EXT;
  int index = 0;
  bool software = false;  // Mesa's llvmpipe device (EGL_MESA_device_software)
  std::string label;      // "device 0 /dev/dri/renderD128", "device 1 software"
};

std::vector<Device> queryDevices(const EGLApi& api) {
  std::vector<Device> devices;
  if (!api.queryDevices || !api.queryDeviceString) return devices;
  EGLint count = 0;
  if (!api.queryDevices(0, nullptr, &count) || count <= 0) return devices;
  std::vector<EGLDeviceEXT> handles(static_cast<std::size_t>(count));
  if (!api.queryDevices(count, handles.data(), &count)) return devices;
  for (EGLint i = 0; i < count; ++i) {
    Device d;
    d.handle = handles[static_cast<std::size_t>(i)];
    d.index = i;
    const char* ext = api.queryDeviceString(d.handle, EGL_EXTENSIONS);
    const std::string extensions = ext ? ext : "";
    d.software = EGLApi::hasWord(extensions, "EGL_MESA_device_software");
    const char* file = nullptr;
    if (EGLApi::hasWord(extensions, "EGL_EXT_device_drm_render_node"))
      file = api.queryDeviceString(d.handle, EGL_DRM_RENDER_NODE_FILE_EXT);
    if (!file && EGLApi::hasWord(extensions, "EGL_EXT_device_drm"))
      file = api.queryDeviceString(d.handle, EGL_DRM_DEVICE_FILE_EXT);
    api.getError();  // a string the device lacks leaves EGL_BAD_PARAMETER: not ours to report
    d.label = "device " + std::to_string(i) + " (" +
              (file         ? std::string(file)
               : d.software ? std::string("software")
                            : "no DRM file") +
              ")";
    devices.push_back(d);
  }
  return devices;
}

class EGLContextImpl final : public GLContext {
 public:
  // `where` names the display for messages and the description: "surfaceless", "device 0
  // /dev/dri/renderD128"; `platform` is "egl surfaceless" or "egl device".
  EGLContextImpl(GLBackend requested, const EGLApi& api, EGLDisplay display,
                 const std::string& where, const std::string& platform)
      : GLContext(requested), api_(api), display_(display) {
    try {
      create(where, platform);
    } catch (...) {
      destroy();
      throw;
    }
  }

  ~EGLContextImpl() override { destroy(); }

  EGLContextImpl(const EGLContextImpl&) = delete;
  EGLContextImpl& operator=(const EGLContextImpl&) = delete;

 protected:
  void makeCurrentNative() override {
    // Still current for EGL, but another partsim context (OSMesa: it shares Mesa's libglapi
    // dispatch with Mesa's EGL) was made current since: EGL would skip a re-bind of the same
    // context and gl* would keep reaching the other one, so unbind first.
    if (api_.getCurrentContext() == context_) releaseNative();
    if (!api_.makeCurrent(display_, surface_, surface_, context_)) {
      const std::string why = api_.lastError();
      throw RunError("eglMakeCurrent failed for the renderer's context: " + why +
                     (why.rfind("EGL_BAD_ACCESS", 0) == 0
                          ? " (an EGL context is current on one thread at a time: release() it "
                            "on the other thread first)"
                          : ""));
    }
  }
  bool isCurrentNative() const override { return api_.getCurrentContext() == context_; }
  void releaseNative() override {
    api_.makeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }

 private:
  void create(const std::string& where, const std::string& platform) {
    EGLint major = 0, minor = 0;
    if (!api_.initialize(display_, &major, &minor)) {
      throw RunError("eglInitialize failed: " + api_.lastError());
    }
    const char* ext = api_.queryString(display_, EGL_EXTENSIONS);
    const std::string extensions = ext ? ext : "";
    const bool surfaceless = EGLApi::hasWord(extensions, "EGL_KHR_surfaceless_context");
    const bool noConfig = EGLApi::hasWord(extensions, "EGL_KHR_no_config_context");
    if (!api_.bindAPI(EGL_OPENGL_API)) {
      throw RunError("no desktop OpenGL (eglBindAPI(EGL_OPENGL_API): " + api_.lastError() + ")");
    }
    EGLConfig config = EGL_NO_CONFIG_KHR;
    if (!(surfaceless && noConfig)) {
      const EGLint want[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                             EGL_NONE};
      EGLint found = 0;
      if (!api_.chooseConfig(display_, want, &config, 1, &found) || found < 1) {
        throw RunError("no EGL config with OpenGL and pbuffers");
      }
    }
    // Asking for 3.3 core gets the newest core version the driver has (4.5 on llvmpipe).
    const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                              3,
                              EGL_CONTEXT_MINOR_VERSION,
                              3,
                              EGL_CONTEXT_OPENGL_PROFILE_MASK,
                              EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                              EGL_NONE};
    context_ = api_.createContext(display_, config, EGL_NO_CONTEXT, attribs);
    if (context_ == EGL_NO_CONTEXT) {
      throw RunError("no OpenGL 3.3 core context (eglCreateContext: " + api_.lastError() + ")");
    }
    if (!surfaceless) {
      const EGLint size[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
      surface_ = api_.createPbufferSurface(display_, config, size);
      if (surface_ == EGL_NO_SURFACE) {
        throw RunError("no 1x1 pbuffer (eglCreatePbufferSurface: " + api_.lastError() + ")");
      }
    }
    makeCurrentNative();
    const char* vendor = api_.queryString(display_, EGL_VENDOR);
    const std::string head = "EGL " + std::to_string(major) + "." + std::to_string(minor) + " " +
                             where + " (" + (vendor ? vendor : "?") + ")";
    finishSetup(api_.getProcAddress, head, platform);
  }

  void destroy() {
    if (context_ != EGL_NO_CONTEXT) {
      if (api_.getCurrentContext() == context_) releaseNative();
      api_.destroyContext(display_, context_);
      context_ = EGL_NO_CONTEXT;
    }
    if (surface_ != EGL_NO_SURFACE) {
      api_.destroySurface(display_, surface_);
      surface_ = EGL_NO_SURFACE;
    }
    // The display stays initialized (eglGetPlatformDisplay hands the same one to the next
    // context; terminating it under another live context would break that one).
  }

  const EGLApi& api_;
  EGLDisplay display_;
  EGLContext context_ = EGL_NO_CONTEXT;
  EGLSurface surface_ = EGL_NO_SURFACE;
};

}  // namespace

std::unique_ptr<GLContext> createEGLContext(GLBackend backend) {
  const std::string flag(glBackendName(backend));
  const EGLApi& api = egl(flag);
  std::vector<std::string> tried;  // why each candidate failed, for the message

  auto attempt = [&](EGLDisplay display, const std::string& where,
                     const std::string& platform) -> std::unique_ptr<GLContext> {
    if (display == EGL_NO_DISPLAY) {
      tried.push_back(where + ": no display (" + api.lastError() + ")");
      return nullptr;
    }
    try {
      return std::make_unique<EGLContextImpl>(backend, api, display, where, platform);
    } catch (const RunError& e) {
      tried.push_back(where + ": " + e.what());
      return nullptr;
    }
  };

  if (backend == GLBackend::EGL || backend == GLBackend::EGLDevice) {
    if (!api.hasClient("EGL_EXT_platform_device") || !api.queryDevices) {
      tried.push_back("devices: libEGL has no EGL_EXT_platform_device/EGL_EXT_device_enumeration");
    } else {
      const std::vector<Device> devices = queryDevices(api);
      if (devices.empty()) tried.push_back("devices: EGL lists none");
      // GPUs first; Mesa's software device only when devices were asked for explicitly (egl
      // goes to the surfaceless platform instead, which is llvmpipe too, without /dev/dri).
      for (const bool software : {false, true}) {
        if (software && backend != GLBackend::EGLDevice) break;
        for (const Device& d : devices) {
          if (d.software != software) continue;
          if (auto ctx = attempt(api.getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, d.handle, nullptr),
                                 d.label, "egl device"))
            return ctx;
        }
      }
      if (backend == GLBackend::EGL && !devices.empty() && tried.empty())
        tried.push_back("devices: no GPU (only Mesa's software device)");
    }
  }
  if (backend == GLBackend::EGL || backend == GLBackend::EGLSurfaceless) {
    if (!api.hasClient("EGL_MESA_platform_surfaceless")) {
      tried.push_back(
          "surfaceless: libEGL has no EGL_MESA_platform_surfaceless (Mesa's EGL, "
          "Debian's libegl-mesa0, provides it)");
    } else if (auto ctx = attempt(api.getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA,
                                                         EGL_DEFAULT_DISPLAY, nullptr),
                                  "surfaceless", "egl surfaceless")) {
      return ctx;
    }
  }
  std::string why;
  for (const std::string& t : tried) why += (why.empty() ? "" : "; ") + t;
  throw RunError("--gl " + flag + ": no EGL OpenGL 3.3 core context: " + why +
                 ". Check with EGL_LOG_LEVEL=debug, install Debian's libegl1, libegl-mesa0 and "
                 "libgl1-mesa-dri, or use --gl osmesa");
}

}  // namespace partsim
