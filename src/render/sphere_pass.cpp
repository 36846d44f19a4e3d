// sphere_pass.cpp — particle upload and the two sphere-impostor draws.
#include "render/sphere_pass.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "core/error.h"

namespace partsim {
namespace {

constexpr const char* kVert = "sphere.vert.glsl";
constexpr const char* kFrag = "sphere.frag.glsl";

glm::vec3 unit(const Vec3f& v, const glm::vec3& fallback) {
  const glm::vec3 g(v[0], v[1], v[2]);
  const float len = glm::length(g);
  return len > 0.0f && std::isfinite(len) ? g / len : fallback;
}

// Same as tangentSlopes() in sphere.vert.glsl, in double.
void tangentSlopes(double lateral, double depth, double r, double& lo, double& hi) {
  const double a = depth * depth - r * r;
  const double root = r * std::sqrt(lateral * lateral + a);
  lo = (lateral * depth - root) / a;
  hi = (lateral * depth + root) / a;
}

}  // namespace

float minSplatPixels(int samples) {
  // With MSAA a sphere of radius 0.5 px covers, wherever its centre falls, coverage summing to
  // about one pixel (alpha-to-coverage over the soft edge). Without it a pixel is drawn only if
  // its centre is inside the silhouette: the nearest centre is at most sqrt(2)/2 px away.
  return samples > 1 ? 0.5f : 0.75f;
}

SpherePass::SpherePass(int samples, std::string defines)
    : samples_(samples),
      defines_(std::move(defines)),
      points_(GLProgram::fromFiles(kVert, kFrag, defines_)) {
  GLfloat range[2] = {1.0f, 1.0f};
  glGetFloatv(GL_POINT_SIZE_RANGE, range);
  maxPointSize_ = std::max(1.0f, range[1]);
  makeStreams(pointStreams_, 0);
  makeStreams(quadStreams_, 1);  // one sphere per instance
  checkGLError("setting up the sphere pass");
}

SpherePass::~SpherePass() {
  for (Streams* s : {&pointStreams_, &quadStreams_}) {
    glDeleteBuffers(3, s->buffers);
    glDeleteVertexArrays(1, &s->vao);
  }
}

void SpherePass::makeStreams(Streams& s, GLuint divisor) {
  glGenVertexArrays(1, &s.vao);
  glGenBuffers(3, s.buffers);
  glBindVertexArray(s.vao);
  const GLint components[3] = {3, 3, 1};  // position, colour, radius
  for (GLuint i = 0; i < 3; ++i) {
    glBindBuffer(GL_ARRAY_BUFFER, s.buffers[i]);
    glEnableVertexAttribArray(i);
    glVertexAttribPointer(i, components[i], GL_FLOAT, GL_FALSE, 0, nullptr);
    glVertexAttribDivisor(i, divisor);
  }
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
}

void SpherePass::upload(Streams& s, const float* positions, const float* colors, const float* radii,
                        std::size_t count) {
  const float* data[3] = {positions, colors, radii};
  const std::size_t bytes[3] = {count * 3 * sizeof(float), count * 3 * sizeof(float),
                                count * sizeof(float)};
  for (int i = 0; i < 3; ++i) {
    glBindBuffer(GL_ARRAY_BUFFER, s.buffers[i]);
    if (bytes[i] > s.capacity[i]) s.capacity[i] = std::max(bytes[i], s.capacity[i] * 3 / 2);
    // Orphan the old storage (the previous draw may still read it), then fill the new one.
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(s.capacity[i]), nullptr, GL_STREAM_DRAW);
    glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(bytes[i]), data[i]);
  }
  glBindBuffer(GL_ARRAY_BUFFER, 0);
}

void SpherePass::setUniforms(const GLProgram& program, const Camera& camera,
                             const RenderSpec& spec) const {
  const glm::mat4& p = camera.projection;
  const glm::vec3 light = camera.toEyeDirection(unit(spec.lightDir, glm::vec3(0, 1, 0)));
  const glm::vec3 up = camera.toEyeDirection(glm::vec3(0, 1, 0));
  glUseProgram(program.id());
  glUniformMatrix4fv(program.uniform("u_view"), 1, GL_FALSE, &camera.view[0][0]);
  glUniform2f(program.uniform("u_projScale"), p[0][0], p[1][1]);
  glUniform2f(program.uniform("u_viewport"), static_cast<float>(camera.width),
              static_cast<float>(camera.height));
  glUniform2f(program.uniform("u_clipRange"), camera.nearPlane, camera.farPlane);
  glUniform1f(program.uniform("u_maxPointSize"), maxPointSize_);
  glUniform2f(program.uniform("u_depthCoeffs"), p[2][2], p[3][2]);
  glUniform3f(program.uniform("u_lightEye"), light.x, light.y, light.z);
  glUniform3f(program.uniform("u_upEye"), up.x, up.y, up.z);
  glUniform1f(program.uniform("u_aaWidth"), samples_ > 1 ? 0.5f : 0.0f);
  glUniform1f(program.uniform("u_minSplat"), spec.minSplat ? minSplatPixels(samples_) : 0.0f);
}

void SpherePass::selectLargeSpheres(const float* positions, const float* colors, const float* radii,
                                    std::size_t count, const Camera& camera) {
  quadPositions_.clear();
  quadColors_.clear();
  quadRadii_.clear();
  // The vertex shader clips each sprite's box to the viewport, so none can be larger than it.
  const double viewportSide = std::max(camera.width, camera.height);
  if (viewportSide <= maxPointSize_) return;
  // Candidates: every sphere whose sprite could exceed 3/4 of the largest point size. The
  // shaders then decide exactly (points draw side <= max, quads side > max); the margin
  // covers the difference between this double arithmetic and the GPU's float.
  const double threshold = 0.75 * maxPointSize_;
  const double pixelsPerNdc = 0.5 * camera.height * camera.projection[1][1];  // = 0.5 W P00
  const glm::mat4& v = camera.view;
  for (std::size_t i = 0; i < count; ++i) {
    const float* x = positions + 3 * i;
    const double r = radii[i];
    const double cx = v[0][0] * x[0] + v[1][0] * x[1] + v[2][0] * x[2] + v[3][0];
    const double cy = v[0][1] * x[0] + v[1][1] * x[1] + v[2][1] * x[2] + v[3][1];
    const double depth = -(v[0][2] * x[0] + v[1][2] * x[1] + v[2][2] * x[2] + v[3][2]);
    if (!(r > 0.0 && depth + r > camera.nearPlane && depth - r < camera.farPlane)) continue;
    bool large = true;  // a sphere crossing the near plane may cover the whole view
    if (depth - r > camera.nearPlane * 1.01) {
      double xlo, xhi, ylo, yhi;
      tangentSlopes(cx, depth, r, xlo, xhi);
      tangentSlopes(cy, depth, r, ylo, yhi);
      large = std::max(xhi - xlo, yhi - ylo) * pixelsPerNdc + 2.0 > threshold;
    }
    if (!large) continue;
    quadPositions_.insert(quadPositions_.end(), x, x + 3);
    quadColors_.insert(quadColors_.end(), colors + 3 * i, colors + 3 * i + 3);
    quadRadii_.push_back(radii[i]);
  }
}

PixelRect SpherePass::footprint(const float* positions, const float* radii, std::size_t count,
                                const Camera& camera, const RenderSpec& spec) const {
  const PixelRect all{0, 0, camera.width, camera.height};
  const double size[2] = {static_cast<double>(camera.width), static_cast<double>(camera.height)};
  const double scale[2] = {camera.projection[0][0], camera.projection[1][1]};
  const double splat = spec.minSplat ? minSplatPixels(samples_) : 0.0;
  const double margin = samples_ > 1 ? 1.0 : 0.5;  // sphere.vert.glsl: u_aaWidth + 0.5
  const glm::mat4& v = camera.view;
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (std::size_t i = 0; i < count; ++i) {
    const float* x = positions + 3 * i;
    const double c[2] = {v[0][0] * x[0] + v[1][0] * x[1] + v[2][0] * x[2] + v[3][0],
                         v[0][1] * x[0] + v[1][1] * x[1] + v[2][1] * x[2] + v[3][1]};
    const double depth = -(v[0][2] * x[0] + v[1][2] * x[1] + v[2][2] * x[2] + v[3][2]);
    if (!(std::isfinite(c[0]) && std::isfinite(c[1]) && std::isfinite(depth) &&
          std::isfinite(radii[i])))
      return all;
    const double pixelMetres =
        std::sqrt(c[0] * c[0] + c[1] * c[1] + depth * depth) * 2.0 / (scale[1] * size[1]);
    const double r = radii[i] > 0.0f ? std::max<double>(radii[i], splat * pixelMetres) : 0.0;
    if (!(r > 0.0 && depth + r > camera.nearPlane && depth - r < camera.farPlane)) continue;
    if (!(depth - r > camera.nearPlane * 1.01)) return all;  // its box may be the viewport
    double box[2][2];  // [axis][lo, hi], pixels, clipped to the viewport as the shader does
    for (int k = 0; k < 2; ++k) {
      double s0, s1;
      tangentSlopes(c[k], depth, r, s0, s1);
      box[k][0] = std::max((s0 * scale[k] * 0.5 + 0.5) * size[k] - margin, 0.0);
      box[k][1] = std::min((s1 * scale[k] * 0.5 + 0.5) * size[k] + margin, size[k]);
    }
    const double half = 0.5 * std::max(box[0][1] - box[0][0], box[1][1] - box[1][0]) + 2.0;
    for (int k = 0; k < 2; ++k) {  // the square sprite of that side about the box's centre
      const double mid = 0.5 * (box[k][0] + box[k][1]);
      lo[k] = std::min(lo[k], mid - half);
      hi[k] = std::max(hi[k], mid + half);
    }
  }
  GLint a[2], b[2];
  for (int k = 0; k < 2; ++k) {
    a[k] = static_cast<GLint>(std::clamp(std::floor(lo[k]), 0.0, size[k]));
    b[k] = static_cast<GLint>(std::clamp(std::ceil(hi[k]), 0.0, size[k]));
  }
  return {a[0], a[1], b[0] - a[0], b[1] - a[1]};
}

void SpherePass::draw(const Frame& frame, const Camera& camera, const RenderSpec& spec) {
  const std::size_t n = frame.particleCount();
  if (frame.positions.size() != 3 * n || frame.colors.size() != 3 * n) {
    throw RunError("render: frame " + std::to_string(frame.index) + " has " + std::to_string(n) +
                   " radii but " + std::to_string(frame.positions.size()) + " position and " +
                   std::to_string(frame.colors.size()) +
                   " colour values (expected 3 per particle)");
  }
  if (n > static_cast<std::size_t>(1) << 30) {
    throw RunError("render: frame " + std::to_string(frame.index) + " has too many particles (" +
                   std::to_string(n) + ")");
  }
  drawSpheres(frame.positions.data(), frame.colors.data(), frame.radii.data(), n, camera, spec);
}

void SpherePass::drawSpheres(const float* positions, const float* colors, const float* radii,
                             std::size_t count, const Camera& camera, const RenderSpec& spec) {
  lastQuadCount_ = 0;
  if (count == 0) return;

  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glEnable(GL_PROGRAM_POINT_SIZE);
  if (samples_ > 1) glEnable(GL_SAMPLE_ALPHA_TO_COVERAGE);  // antialiased silhouettes

  upload(pointStreams_, positions, colors, radii, count);
  setUniforms(points_, camera, spec);
  glBindVertexArray(pointStreams_.vao);
  glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(count));

  selectLargeSpheres(positions, colors, radii, count, camera);
  lastQuadCount_ = quadRadii_.size();
  if (lastQuadCount_ > 0) {
    if (!quads_) {
      const std::string defines = defines_.empty() ? "SPHERE_QUADS" : defines_ + "\nSPHERE_QUADS";
      quads_.emplace(GLProgram::fromFiles(kVert, kFrag, defines));
    }
    upload(quadStreams_, quadPositions_.data(), quadColors_.data(), quadRadii_.data(),
           lastQuadCount_);
    setUniforms(*quads_, camera, spec);
    glBindVertexArray(quadStreams_.vao);
    glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(lastQuadCount_));
  }

  glBindVertexArray(0);
  glUseProgram(0);
  glDisable(GL_SAMPLE_ALPHA_TO_COVERAGE);
  glDisable(GL_PROGRAM_POINT_SIZE);
  checkGLError(defines_.empty() ? "the sphere pass (particles)" : "the sphere pass (colliders)");
}

}  // namespace partsim
