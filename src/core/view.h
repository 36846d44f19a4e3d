// view.h — how a scene is looked at: camera and render settings, shared by the
// scene builder (which fills them from TOML) and the renderer (which uses them).
#pragma once

#include <array>
#include <cmath>
#include <initializer_list>
#include <vector>

namespace partsim {

using Vec3f = std::array<float, 3>;

// A camera keyframe ([[camera.key]]): where the camera is at time t.
struct CameraKey {
  double t = 0.0;  // seconds of simulated time
  Vec3f eye{0.0f, 2.0f, 6.0f};
  Vec3f target{0.0f, 1.0f, 0.0f};
  float fovDeg = 45.0f;
};

struct CameraSpec {
  Vec3f eye{0.0f, 2.0f, 6.0f};
  Vec3f target{0.0f, 1.0f, 0.0f};
  Vec3f up{0.0f, 1.0f, 0.0f};
  float fovDeg = 45.0f;  // vertical field of view
  float nearPlane = 0.05f;
  float farPlane = 200.0f;
  // A moving camera (render/camera.h cameraAt): keyframes, in increasing t (empty: eye,
  // target and fov above, still), then an orbit of the eye about the target around `up`.
  std::vector<CameraKey> keys;
  float orbitDegPerSec = 0.0f;  // degrees per second, counter-clockwise seen from above
  int follow = -1;  // >= 0: the target is this [[particle]] entry, the eye keeps its offset
  bool moves() const { return !keys.empty() || orbitDegPerSec != 0.0f || follow >= 0; }
};

// Camera coordinates (eye, target) are within ±kMaxCameraCoordinate metres: then every float
// of the view matrix is finite (1e15² · 3 < FLT_MAX).
inline constexpr double kMaxCameraCoordinate = 1e15;

// Why the renderer cannot look through a camera. cameraProblem() decides it in float, as the
// renderer computes the view (render/camera.cpp calls it), so that `partsim check` (the scene
// parser calls it too) and `partsim render` always agree.
enum class CameraProblem {
  kNone,
  kOutOfRange,  // a coordinate of eye or target not finite, or beyond kMaxCameraCoordinate
  kSamePoint,   // |target - eye| <= 1e-6 m: no view direction
  kUpParallel,  // up is zero or within 1e-4 rad of the view direction
};
inline CameraProblem cameraProblem(const CameraSpec& c) {
  const auto norm = [](float x, float y, float z) { return std::sqrt(x * x + y * y + z * z); };
  for (const Vec3f* p : {&c.eye, &c.target})
    for (float v : *p)
      if (!(std::abs(v) <= static_cast<float>(kMaxCameraCoordinate)))
        return CameraProblem::kOutOfRange;
  for (float v : c.up)
    if (!std::isfinite(v)) return CameraProblem::kUpParallel;
  const float f[3] = {c.target[0] - c.eye[0], c.target[1] - c.eye[1], c.target[2] - c.eye[2]};
  const float fl = norm(f[0], f[1], f[2]), ul = norm(c.up[0], c.up[1], c.up[2]);
  if (!(fl > 1e-6f)) return CameraProblem::kSamePoint;
  if (!(ul > 1e-6f)) return CameraProblem::kUpParallel;
  const float n[3] = {f[0] / fl, f[1] / fl, f[2] / fl};
  const float u[3] = {c.up[0] / ul, c.up[1] / ul, c.up[2] / ul};
  const float sinAngle =
      norm(n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]);
  return sinAngle > 1e-4f ? CameraProblem::kNone : CameraProblem::kUpParallel;
}
inline const char* cameraProblemText(CameraProblem p) {
  switch (p) {
    case CameraProblem::kOutOfRange:
      return "eye and target must be finite, within ±1e15 m";
    case CameraProblem::kSamePoint:
      return "degenerate camera: eye and target are the same point";
    case CameraProblem::kUpParallel:
      return "degenerate camera: 'up' is parallel to the view direction (eye -> target)";
    case CameraProblem::kNone:
      break;
  }
  return "";
}

// Which OpenGL context backend draws (render/gl_context.h; the command line's --gl). Not a scene
// key: on llvmpipe every backend gives the same pixels.
enum class GLBackend {
  OSMesa,          // "osmesa": Mesa's offscreen library (libOSMesa), software (llvmpipe)
  EGL,             // "egl": an EGL GPU device if there is one, else Mesa's surfaceless platform
  EGLDevice,       // "egl-device": EGL_EXT_platform_device only (a GPU first, else Mesa's software
                   // device)
  EGLSurfaceless,  // "egl-surfaceless": EGL_MESA_platform_surfaceless only
};

inline constexpr int kMaxMotionBlur = 16;  // sub-frames per output frame, at most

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
  // Drop shadows: with shadows on, a particle too high for its contact shadow still casts a
  // faint disc straight below it, at any height (render/shadow_pass.h), so a cloud in the air
  // does not read as lying on the ground.
  bool dropShadows = true;
  // Drop lines: a thin line from each particle whose centre is more than dropLineMinHeight
  // metres above the ground straight down to the ground (render/drop_lines.h).
  bool dropLines = false;
  float dropLineMinHeight = 0.25f;
  // Minimum splat: no particle is drawn with a silhouette smaller than about one pixel
  // (shaders/sphere.vert.glsl), so far particles do not flicker between 0 and 1 pixel.
  bool minSplat = true;
  // Motion blur: each output frame is the mean of this many pictures at equally spaced times
  // over the frame interval before it, the last at the frame's own time (app/pipeline.cpp
  // simulates the sub-frames, render/image_average.h averages them). 1: none.
  int motionBlur = 1;

  GLBackend gl = GLBackend::OSMesa;  // set from the command line (--gl), never from the scene
};

}  // namespace partsim
