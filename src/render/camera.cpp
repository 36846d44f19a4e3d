// camera.cpp — CameraSpec -> view/projection matrices, with clear errors for degenerate input.
#include "render/camera.h"

#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <string>

#include "core/error.h"

namespace partsim {
namespace {

glm::vec3 toGlm(const Vec3f& v) { return {v[0], v[1], v[2]}; }

bool finite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

}  // namespace

Camera makeCamera(const CameraSpec& spec, int width, int height) {
  Camera cam;
  cam.eye = toGlm(spec.eye);
  cam.target = toGlm(spec.target);
  const glm::vec3 up = toGlm(spec.up);
  if (!finite(cam.eye) || !finite(cam.target) || !finite(up)) {
    throw InputError("camera: eye, target and up must be finite numbers");
  }
  const glm::vec3 forward = cam.target - cam.eye;
  if (glm::length(forward) <= 1e-6f) {
    throw InputError("camera: eye and target are the same point; the view direction is undefined");
  }
  if (glm::length(up) <= 1e-6f ||
      glm::length(glm::cross(glm::normalize(forward), glm::normalize(up))) <= 1e-4f) {
    throw InputError(
        "camera: up must be non-zero and not parallel to the view direction (eye -> target)");
  }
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

}  // namespace partsim
