// camera.h — the view and projection matrices of a CameraSpec (GLM conventions:
// right-handed eye space looking down -z, clip depth -1..1), plus what the passes derive.
// Usage: Camera cam = makeCamera(spec, width, height);  // throws InputError if degenerate
#pragma once

#include <glm/glm.hpp>

#include "core/frame.h"
#include "core/view.h"

namespace partsim {

struct Camera {
  glm::mat4 view{1.0f};        // glm::lookAt(eye, target, up)
  glm::mat4 projection{1.0f};  // glm::perspective(fovDeg vertical, width/height, near, far)
  glm::vec3 eye{0.0f};
  glm::vec3 target{0.0f};
  float nearPlane = 0.05f;
  float farPlane = 200.0f;
  int width = 1;
  int height = 1;

  // Eye-space direction of a world-space direction (no translation).
  glm::vec3 toEyeDirection(const glm::vec3& world) const { return glm::mat3(view) * world; }
};

// The still camera of a moving CameraSpec at simulated time t (a still one: itself).
// 1. Keyframes: eye, target and fov follow a cubic Hermite curve through the keys, with
//    Catmull–Rom tangents for unevenly spaced keys, m_i = (p_{i+1} − p_{i−1}) / (t_{i+1} −
//    t_{i−1}), and zero tangents at the first and last key (the camera eases in and out);
//    before the first key it stays at the first, after the last at the last. C¹: no jumps in
//    position or speed at a key. A single key is a still camera.
// 2. Orbit: the eye is then turned about the target, around `up`, by orbitDegPerSec · t.
// 3. Follow: with spec.follow >= 0 and `followed` (that particle's position in the frame),
//    the camera is moved by followed − target: the target is the particle, the eye keeps its
//    offset from it (the view direction of steps 1–2).
// Limits: the curve can overshoot between keys that turn sharply (a cubic, not a spline
// under tension); eye and target are interpolated on their own, so the view direction is
// whatever their difference gives.
CameraSpec cameraAt(const CameraSpec& spec, double t, const float* followed = nullptr);
// cameraAt(spec, frame.time) with the followed particle taken from the frame's positions
// (the [[particle]] entries come first there; a particle the frame lacks is not followed).
CameraSpec cameraFor(const CameraSpec& spec, const Frame& frame);

// Throws InputError if the camera cannot be built (eye == target, up parallel to the view
// direction, fov outside (0, 180), near <= 0 or far <= near, or a non-positive image size).
Camera makeCamera(const CameraSpec& spec, int width, int height);

}  // namespace partsim
