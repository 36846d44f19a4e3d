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

}  // namespace partsim
