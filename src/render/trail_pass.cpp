// trail_pass.cpp — one GL_LINE_STRIP_ADJACENCY per trail (its end points repeated as their own
// neighbours), separated by primitive restarts; one draw per TrailDraw (its width).
#include "render/trail_pass.h"

#include <algorithm>
#include <string>

#include "core/error.h"

namespace partsim {
namespace {

constexpr std::uint32_t kRestart = 0xffffffffu;

}  // namespace

void validateTrails(const Frame& frame) {
  for (std::size_t k = 0; k < frame.trails.size(); ++k) {
    const TrailDraw& t = frame.trails[k];
    const std::string where =
        "render: frame " + std::to_string(frame.index) + ", trail set " + std::to_string(k) + ": ";
    if (t.points.size() % 3 != 0) {
      throw RunError(where + std::to_string(t.points.size()) +
                     " point values (expected 3 per point)");
    }
    if (t.colors.size() != t.points.size()) {
      throw RunError(where + std::to_string(t.colors.size()) + " colour values for " +
                     std::to_string(t.points.size() / 3) + " points (expected 3 per point)");
    }
    const std::size_t n = t.points.size() / 3;
    if (n >= kRestart / 2) throw RunError(where + "too many points");
    if (t.offsets.empty()) {
      if (n != 0) throw RunError(where + "points but no offsets (expected trails + 1 offsets)");
      continue;
    }
    if (t.offsets.front() != 0 || t.offsets.back() != n) {
      throw RunError(where + "offsets must run from 0 to the point count " + std::to_string(n) +
                     ", got " + std::to_string(t.offsets.front()) + " .. " +
                     std::to_string(t.offsets.back()));
    }
    for (std::size_t i = 1; i < t.offsets.size(); ++i) {
      if (t.offsets[i] < t.offsets[i - 1]) {
        throw RunError(where + "offsets decrease at entry " + std::to_string(i));
      }
    }
    if (!(t.width >= 0.0f && t.width < 1e4f)) {
      throw RunError(where + "width must be a number of pixels >= 0, got " +
                     std::to_string(t.width));
    }
  }
}

TrailPass::TrailPass()
    : program_(GLProgram::fromFiles("trail.vert.glsl", "trail.geom.glsl", "trail.frag.glsl", "")) {
  glGenVertexArrays(1, &vao_);
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, points_.id());
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  glBindBuffer(GL_ARRAY_BUFFER, colors_.id());
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, 0, nullptr);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, indices_.id());
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  checkGLError("setting up the trail pass");
}

TrailPass::~TrailPass() { glDeleteVertexArrays(1, &vao_); }

void TrailPass::drawSets(const std::vector<TrailDraw>& sets, const Camera& camera,
                         const RenderSpec& spec) {
  // Colours with alpha and the strips' indices, every trail set into the same buffers.
  std::size_t pointCount = 0;
  for (const TrailDraw& t : sets) pointCount += t.points.size() / 3;
  if (pointCount == 0) return;
  rgba_.resize(4 * pointCount);
  strip_.clear();
  firstIndex_.clear();
  std::size_t base = 0;
  for (const TrailDraw& t : sets) {
    firstIndex_.push_back(strip_.size());
    for (std::size_t k = 0; k + 1 < t.offsets.size(); ++k) {
      const std::uint32_t a = t.offsets[k], b = t.offsets[k + 1];
      const float last = b > a + 1 ? static_cast<float>(b - a - 1) : 1.0f;
      for (std::uint32_t i = a; i < b; ++i) {
        float* c = &rgba_[4 * (base + i)];
        c[0] = t.colors[3 * i];
        c[1] = t.colors[3 * i + 1];
        c[2] = t.colors[3 * i + 2];
        // 0 at the oldest point, 1 at the newest; lines that are not paths stay opaque
        c[3] = t.fade ? static_cast<float>(i - a) / last : 1.0f;
      }
      if (b < a + 2) continue;  // a single point has no segment
      const auto first = static_cast<std::uint32_t>(base + a);
      const auto end = static_cast<std::uint32_t>(base + b);
      strip_.push_back(first);  // the oldest point is its own predecessor
      for (std::uint32_t i = first; i < end; ++i) strip_.push_back(i);
      strip_.push_back(end - 1);  // and the newest its own successor
      strip_.push_back(kRestart);
    }
    base += t.points.size() / 3;
  }
  firstIndex_.push_back(strip_.size());
  if (strip_.empty()) return;

  glBindVertexArray(vao_);
  points_.reserve(GL_ARRAY_BUFFER, 3 * pointCount * sizeof(float));
  std::size_t at = 0;
  for (const TrailDraw& t : sets) {
    const std::size_t bytes = t.points.size() * sizeof(float);
    if (bytes > 0)
      glBufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(at), static_cast<GLsizeiptr>(bytes),
                      t.points.data());
    at += bytes;
  }
  colors_.upload(GL_ARRAY_BUFFER, rgba_.data(), rgba_.size() * sizeof(float));
  indices_.upload(GL_ELEMENT_ARRAY_BUFFER, strip_.data(), strip_.size() * sizeof(std::uint32_t));

  const glm::mat4 viewProjection = camera.projection * camera.view;
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_FALSE);
  glEnable(GL_BLEND);
  // The ribbons' edges are antialiased in the shader: multisampling would add nothing but
  // rasterisation work, so it is off. (measurements: docs/notes-render-io.md#trail_passcpp)
  glDisable(GL_MULTISAMPLE);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glEnable(GL_PRIMITIVE_RESTART);
  glPrimitiveRestartIndex(kRestart);
  glUseProgram(program_.id());
  glUniformMatrix4fv(program_.uniform("u_viewProjection"), 1, GL_FALSE, &viewProjection[0][0]);
  glUniform2f(program_.uniform("u_viewport"), static_cast<float>(camera.width),
              static_cast<float>(camera.height));
  const GLint halfWidth = program_.uniform("u_halfWidth");
  const GLint alphaScale = program_.uniform("u_alphaScale");
  for (std::size_t k = 0; k < sets.size(); ++k) {
    const std::size_t count = firstIndex_[k + 1] - firstIndex_[k];
    if (count == 0) continue;
    // Width in pixels at 720 rows, scaled with the image. Thinner than a pixel, a ribbon is
    // drawn one pixel wide and proportionally fainter (a solid sub-pixel sliver would break up
    // into dots under MSAA).
    const float width = sets[k].width * static_cast<float>(spec.height) / 720.0f;
    const float drawn = std::max(width, 1.0f);
    glUniform1f(halfWidth, 0.5f * drawn);
    glUniform1f(alphaScale, width / drawn);
    glDrawElements(GL_LINE_STRIP_ADJACENCY, static_cast<GLsizei>(count), GL_UNSIGNED_INT,
                   reinterpret_cast<const void*>(firstIndex_[k] * sizeof(std::uint32_t)));
  }
  glBindVertexArray(0);
  glUseProgram(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  glDisable(GL_PRIMITIVE_RESTART);
  glDisable(GL_BLEND);
  glEnable(GL_MULTISAMPLE);
  glDepthMask(GL_TRUE);
  checkGLError("the trail pass");
}

}  // namespace partsim
