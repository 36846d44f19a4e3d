// sphere_pass.h — draws a Frame's particles as lit sphere impostors (shaders/sphere.*.glsl):
// GL_POINTS sprites, with the few spheres too big for GL_POINT_SIZE_RANGE drawn as instanced
// quads by the same fragment shader. Uploads the particle arrays every frame (orphaning).
// Usage: SpherePass pass(samples); pass.draw(frame, camera, spec);  // target already bound
#pragma once

#include <cstddef>
#include <vector>

#include "core/frame.h"
#include "core/view.h"
#include "render/camera.h"
#include "render/gl_api.h"
#include "render/gl_program.h"

namespace partsim {

class SpherePass {
 public:
  explicit SpherePass(int samples);
  ~SpherePass();
  SpherePass(const SpherePass&) = delete;
  SpherePass& operator=(const SpherePass&) = delete;

  // Throws RunError if the frame's arrays disagree in length, or on a GL error.
  void draw(const Frame& frame, const Camera& camera, const RenderSpec& spec);

  float maxPointSize() const { return maxPointSize_; }
  // How many particles the last draw() sent to the quad path (for tests and statistics).
  std::size_t lastQuadCount() const { return lastQuadCount_; }

 private:
  // Three vertex buffers (positions, colours, radii) behind one vertex array.
  struct Streams {
    GLuint vao = 0;
    GLuint buffers[3] = {0, 0, 0};
    std::size_t capacity[3] = {0, 0, 0};  // bytes allocated in each buffer
  };
  void makeStreams(Streams& s, GLuint divisor);
  void upload(Streams& s, const float* positions, const float* colors, const float* radii,
              std::size_t count);
  void setUniforms(const GLProgram& program, const Camera& camera, const RenderSpec& spec) const;
  // Copies the particles that may be too big for a point sprite into quadPositions_ etc.
  void selectLargeSpheres(const Frame& frame, const Camera& camera);

  int samples_;
  float maxPointSize_ = 1.0f;
  GLProgram points_;
  GLProgram quads_;
  Streams pointStreams_;
  Streams quadStreams_;
  std::vector<float> quadPositions_, quadColors_, quadRadii_;
  std::size_t lastQuadCount_ = 0;
};

}  // namespace partsim
