// camera.cpp — CameraSpec -> view/projection matrices, with clear errors for degenerate input.
#include "render/camera.h"

#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <string>

#include "core/error.h"

namespace partsim {
namespace {

glm::vec3 toGlm(const Vec3f& v) { return {v[0], v[1], v[2]}; }

}  // namespace

Camera makeCamera(const CameraSpec& spec, int width, int height) {
  Camera cam;
  cam.eye = toGlm(spec.eye);
  cam.target = toGlm(spec.target);
  const glm::vec3 up = toGlm(spec.up);
  if (const CameraProblem p = cameraProblem(spec); p != CameraProblem::kNone)
    throw InputError(std::string("camera: ") + cameraProblemText(p));
  if (!(spec.fovDeg > 0.0f && spec.fovDeg < 180.0f)) {
    throw InputError("camera: fov must be between 0 and 180 degrees, got " +
                     std::to_string(spec.fovDeg));
  }
  if (!(spec.nearPlane > 0.0f && spec.farPlane > spec.nearPlane && std::isfinite(spec.farPlane))) {
    throw InputError("camera: need 0 < near < far, got near " + std::to_string(spec.nearPlane) +
                     ", far " + std::to_string(spec.farPlane));
  }
  if (width <= 0 || height <= 0) {
    throw InputError("render: image size must be positive, got " + std::to_string(width) + "x" +
                     std::to_string(height));
  }
  cam.nearPlane = spec.nearPlane;
  cam.farPlane = spec.farPlane;
  cam.width = width;
  cam.height = height;
  cam.view = glm::lookAt(cam.eye, cam.target, up);
  cam.projection = glm::perspective(glm::radians(spec.fovDeg),
                                    static_cast<float>(width) / static_cast<float>(height),
                                    spec.nearPlane, spec.farPlane);
  return cam;
}


namespace {

// The cubic Hermite basis on [0, 1]: p(s) = h00 p0 + h10 Δt m0 + h01 p1 + h11 Δt m1.
struct Hermite {
  double h00, h10, h01, h11;
  explicit Hermite(double s)
      : h00(2 * s * s * s - 3 * s * s + 1),
        h10(s * s * s - 2 * s * s + s),
        h01(-2 * s * s * s + 3 * s * s),
        h11(s * s * s - s * s) {}
};

// Component `c` of a key's eye (0-2), target (3-5) or fov (6).
double part(const CameraKey& k, int c) {
  return c < 3 ? k.eye[c] : c < 6 ? k.target[c - 3] : k.fovDeg;
}

// The Catmull–Rom tangent of component c at key i (zero at the ends).
double tangent(const std::vector<CameraKey>& keys, std::size_t i, int c) {
  if (i == 0 || i + 1 >= keys.size()) return 0.0;
  return (part(keys[i + 1], c) - part(keys[i - 1], c)) / (keys[i + 1].t - keys[i - 1].t);
}

void interpolateKeys(const std::vector<CameraKey>& keys, double t, CameraSpec& out) {
  std::size_t i = 0;  // the segment [keys[i], keys[i + 1]] holding t
  while (i + 2 < keys.size() && t > keys[i + 1].t) ++i;
  double v[7];
  if (keys.size() == 1 || t <= keys.front().t || t >= keys.back().t) {
    const CameraKey& k = t >= keys.back().t ? keys.back() : keys.front();
    for (int c = 0; c < 7; ++c) v[c] = part(k, c);
  } else {
    const CameraKey &a = keys[i], &b = keys[i + 1];
    const double dt = b.t - a.t;
    const Hermite h((t - a.t) / dt);
    for (int c = 0; c < 7; ++c)
      v[c] = h.h00 * part(a, c) + h.h10 * dt * tangent(keys, i, c) + h.h01 * part(b, c) +
             h.h11 * dt * tangent(keys, i + 1, c);
  }
  for (int c = 0; c < 3; ++c) {
    out.eye[c] = static_cast<float>(v[c]);
    out.target[c] = static_cast<float>(v[c + 3]);
  }
  out.fovDeg = static_cast<float>(v[6]);
}

// Rodrigues' rotation of eye − target by `angle` (radians) about the unit axis `up`.
void orbit(CameraSpec& c, double angle) {
  const glm::dvec3 axis = glm::normalize(glm::dvec3(c.up[0], c.up[1], c.up[2]));
  const glm::dvec3 r(c.eye[0] - c.target[0], c.eye[1] - c.target[1], c.eye[2] - c.target[2]);
  const glm::dvec3 turned = r * std::cos(angle) + glm::cross(axis, r) * std::sin(angle) +
                            axis * glm::dot(axis, r) * (1.0 - std::cos(angle));
  for (int k = 0; k < 3; ++k) c.eye[k] = static_cast<float>(c.target[k] + turned[k]);
}

}  // namespace

CameraSpec cameraAt(const CameraSpec& spec, double t, const float* followed) {
  CameraSpec c = spec;
  if (!spec.keys.empty()) interpolateKeys(spec.keys, t, c);
  if (spec.orbitDegPerSec != 0.0f)
    orbit(c, static_cast<double>(spec.orbitDegPerSec) * t * M_PI / 180.0);
  if (spec.follow >= 0 && followed != nullptr)
    for (int k = 0; k < 3; ++k) {
      c.eye[k] += followed[k] - c.target[k];
      c.target[k] = followed[k];
    }
  return c;
}

CameraSpec cameraFor(const CameraSpec& spec, const Frame& frame) {
  const auto i = static_cast<std::size_t>(spec.follow);
  const bool has = spec.follow >= 0 && 3 * i + 2 < frame.positions.size();
  return cameraAt(spec, frame.time, has ? &frame.positions[3 * i] : nullptr);
}

}  // namespace partsim
