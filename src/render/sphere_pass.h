// sphere_pass.h — draws lit sphere impostors (shaders/sphere.*.glsl): a Frame's particles, or
// any list of spheres (the scene's sphere colliders use a second, less glossy instance).
// GL_POINTS sprites, with the few spheres too big for GL_POINT_SIZE_RANGE drawn as instanced
// quads by the same fragment shader (that program is compiled the first time one is needed).
// Uploads the sphere arrays every draw (orphaning).
// Usage: SpherePass pass(samples); pass.draw(frame, camera, spec);  // target already bound
//        SpherePass colliders(samples, SpherePass::kMatte); colliders.drawSpheres(...);
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "core/frame.h"
#include "core/view.h"
#include "render/camera.h"
#include "render/gl_api.h"
#include "render/gl_program.h"
#include "render/render_target.h"

namespace partsim {

// The least silhouette radius, in pixels, of a sphere drawn with RenderSpec::minSplat at
// `samples` samples per pixel (shaders/sphere.vert.glsl).
float minSplatPixels(int samples);

class SpherePass {
 public:
  // Shader defines of a less glossy material (sphere colliders), for the constructor.
  static constexpr const char* kMatte = "SPECULAR_STRENGTH 0.16\nSHININESS 28.0";

  // `defines` go to both shader stages (empty: the particles' glossy look).
  explicit SpherePass(int samples, std::string defines = "");
  ~SpherePass();
  SpherePass(const SpherePass&) = delete;
  SpherePass& operator=(const SpherePass&) = delete;

  // The frame's particles. Throws RunError if the frame's arrays disagree in length, or on a
  // GL error.
  void draw(const Frame& frame, const Camera& camera, const RenderSpec& spec);
  // `count` spheres: xyz, rgb and one radius each. Throws RunError on a GL error.
  void drawSpheres(const float* positions, const float* colors, const float* radii,
                   std::size_t count, const Camera& camera, const RenderSpec& spec);

  // A rectangle that holds every pixel drawSpheres() of these spheres can touch: the vertex
  // shader's box of each (silhouette, minimum splat, margin, the point sprite's square), in
  // double, widened by 2 px for the GPU's float; the whole viewport when a sphere reaches
  // near the near plane or a value is not finite.
  PixelRect footprint(const float* positions, const float* radii, std::size_t count,
                      const Camera& camera, const RenderSpec& spec) const;

  float maxPointSize() const { return maxPointSize_; }
  // How many spheres the last draw sent to the quad path (for tests and statistics).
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
  // Copies the spheres that may be too big for a point sprite into quadPositions_ etc.
  void selectLargeSpheres(const float* positions, const float* colors, const float* radii,
                          std::size_t count, const Camera& camera);

  int samples_;
  std::string defines_;
  float maxPointSize_ = 1.0f;
  GLProgram points_;
  std::optional<GLProgram> quads_;  // compiled when the first large sphere appears
  Streams pointStreams_;
  Streams quadStreams_;
  std::vector<float> quadPositions_, quadColors_, quadRadii_;
  std::size_t lastQuadCount_ = 0;
};

}  // namespace partsim
