// view.h — how a scene is looked at: camera and render settings, shared by the
// scene builder (which fills them from TOML) and the renderer (which uses them).
#pragma once

#include <array>

namespace partsim {

using Vec3f = std::array<float, 3>;

struct CameraSpec {
  Vec3f eye{0.0f, 2.0f, 6.0f};
  Vec3f target{0.0f, 1.0f, 0.0f};
  Vec3f up{0.0f, 1.0f, 0.0f};
  float fovDeg = 45.0f;  // vertical field of view
  float nearPlane = 0.05f;
  float farPlane = 200.0f;
};

// Which OpenGL context backend draws (render/gl_context.h; the command line's --gl). Not a scene
// key: on llvmpipe every backend gives the same pixels.
enum class GLBackend {
  OSMesa,          // "osmesa": Mesa's offscreen library (libOSMesa), software (llvmpipe)
  EGL,             // "egl": an EGL GPU device if there is one, else Mesa's surfaceless platform
  EGLDevice,       // "egl-device": EGL_EXT_platform_device only (a GPU first, else Mesa's software
                   // device)
  EGLSurfaceless,  // "egl-surfaceless": EGL_MESA_platform_surfaceless only
};

struct RenderSpec {
  int width = 1280;
  int height = 720;
  Vec3f background{0.05f, 0.05f, 0.08f};
  int msaa = 4;  // samples; 1 disables multisampling

  // Ground: a checkered square in the plane y = groundHeight, centred below the camera target.
  bool ground = true;
  float groundHeight = 0.0f;
  float groundExtent = 20.0f;  // half-size of the square, metres
  float groundTile = 0.5f;     // checker tile size, metres
  Vec3f groundColorA{0.32f, 0.33f, 0.36f};
  Vec3f groundColorB{0.26f, 0.27f, 0.30f};

  Vec3f lightDir{-0.4f, 1.0f, 0.6f};  // towards the light (normalised by the renderer)

  // Contact shadows: soft dark blobs on the ground under each particle (and sphere),
  // darker and smaller the closer the object is to the ground.
  bool shadows = true;

  GLBackend gl = GLBackend::OSMesa;  // set from the command line (--gl), never from the scene
};

}  // namespace partsim
