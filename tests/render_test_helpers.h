// render_test_helpers.h — shared by the renderer tests: one-shot rendering of a frame, the
// test colours, and classifiers that hold on the lit and the unlit side of a ball of that
// colour (its darkest shade, ambient only, is about 36/255 in its channel) but not on the
// background, the ground, or an antialiased edge pixel less than about half covered.
#pragma once

#include <cstdint>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "core/frame.h"
#include "core/image.h"
#include "core/view.h"
#include "render/renderer.h"

namespace partsim {

inline Image renderOnce(const RenderSpec& spec, const CameraSpec& cam, const Frame& frame) {
  Renderer r(spec, cam);
  r.render(frame);
  Image img;
  r.readback(img);
  return img;
}

// A w x h spec with the defaults otherwise.
inline RenderSpec smallSpec(int w = 160, int h = 120) {
  RenderSpec spec;
  spec.width = w;
  spec.height = h;
  return spec;
}

inline CameraSpec camera(glm::vec3 eye, glm::vec3 target) {
  CameraSpec cam;
  cam.eye = {eye.x, eye.y, eye.z};
  cam.target = {target.x, target.y, target.z};
  return cam;
}

inline void addParticle(Frame& f, glm::vec3 p, glm::vec3 color, float radius) {
  f.positions.insert(f.positions.end(), {p.x, p.y, p.z});
  f.colors.insert(f.colors.end(), {color.x, color.y, color.z});
  f.radii.push_back(radius);
}

inline const glm::vec3 kRed{1.0f, 0.05f, 0.05f};
inline const glm::vec3 kBlue{0.05f, 0.1f, 1.0f};
inline const glm::vec3 kGreen{0.1f, 1.0f, 0.1f};

inline bool isRed(const std::uint8_t* p) { return p[0] > p[1] + 20 && p[0] > p[2] + 20; }
inline bool isBlue(const std::uint8_t* p) { return p[2] > p[0] + 20 && p[2] > p[1] + 20; }
inline bool isGreen(const std::uint8_t* p) { return p[1] > p[0] + 20 && p[1] > p[2] + 20; }

// Where glm says a world point lands, in Image pixel coordinates (x right, y down, pixel
// (i, j) covering [i, i+1) x [j, j+1)).
inline glm::vec2 projectToImage(const CameraSpec& c, int w, int h, glm::vec3 p) {
  const glm::mat4 view = glm::lookAt(glm::vec3(c.eye[0], c.eye[1], c.eye[2]),
                                     glm::vec3(c.target[0], c.target[1], c.target[2]),
                                     glm::vec3(c.up[0], c.up[1], c.up[2]));
  const glm::mat4 proj =
      glm::perspective(glm::radians(c.fovDeg), float(w) / float(h), c.nearPlane, c.farPlane);
  const glm::vec4 clip = proj * view * glm::vec4(p, 1.0f);
  const glm::vec3 ndc = glm::vec3(clip) / clip.w;
  return {(ndc.x * 0.5f + 0.5f) * float(w), float(h) - (ndc.y * 0.5f + 0.5f) * float(h)};
}

}  // namespace partsim
