// surface_pass.cpp — the faces built on the CPU (six per box, one per plane patch; two
// triangles each, with the face's normal, position on the face and size per vertex), sorted
// far to near when translucent, and drawn in one call.
#include "render/surface_pass.h"

#include <algorithm>
#include <cmath>

namespace partsim {
namespace {

constexpr int kFloatsPerVertex = 14;  // position 3, normal 3, on-face 2, face size 2, colour 4
constexpr float kEdgePixels = 0.75f;  // half an edge line's width, pixels

bool ofKind(float opacity, bool translucent) { return (opacity < 1.0f) == translucent; }

glm::vec3 vec(const std::array<float, 3>& a) { return {a[0], a[1], a[2]}; }

glm::vec3 unit(const Vec3f& v, const glm::vec3& fallback) {
  const glm::vec3 g(v[0], v[1], v[2]);
  const float len = glm::length(g);
  return len > 0.0f && std::isfinite(len) ? g / len : fallback;
}

void addBoxFaces(const BoxDraw& box, std::vector<SurfaceFace>& out) {
  const glm::vec3 lo = vec(box.min), hi = vec(box.max), s = hi - lo;
  const glm::vec4 color(box.color[0], box.color[1], box.color[2], box.opacity);
  const glm::vec3 x(s.x, 0, 0), y(0, s.y, 0), z(0, 0, s.z);
  // Corner and edges of each face, ordered so that a x b points out of the box.
  out.push_back({lo, z, y, color});                  // -x
  out.push_back({{hi.x, lo.y, lo.z}, y, z, color});  // +x
  out.push_back({lo, x, z, color});                  // -y
  out.push_back({{lo.x, hi.y, lo.z}, z, x, color});  // +y
  out.push_back({lo, y, x, color});                  // -z
  out.push_back({{lo.x, lo.y, hi.z}, x, y, color});  // +z
}

void addPlaneFace(const PlaneDraw& p, std::vector<SurfaceFace>& out) {
  const glm::vec3 u = vec(p.u), v = vec(p.v);
  out.push_back(
      {vec(p.center) - u - v, 2.0f * u, 2.0f * v, {p.color[0], p.color[1], p.color[2], p.opacity}});
}

// Two triangles of the face, kFloatsPerVertex floats per vertex, appended to `out`.
void appendFace(const SurfaceFace& f, std::vector<float>& out) {
  const float la = glm::length(f.a), lb = glm::length(f.b);
  const glm::vec3 c = glm::cross(f.a, f.b);
  const float lc = glm::length(c);
  const glm::vec3 n = lc > 0.0f ? c / lc : glm::vec3(0, 1, 0);
  static constexpr float kST[6][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 0}, {1, 1}, {0, 1}};
  for (const auto& st : kST) {
    const glm::vec3 p = f.corner + st[0] * f.a + st[1] * f.b;
    out.insert(out.end(), {p.x, p.y, p.z, n.x, n.y, n.z, st[0] * la, st[1] * lb, la, lb, f.color.r,
                           f.color.g, f.color.b, f.color.a});
  }
}

}  // namespace

bool anySurfaces(const Frame& frame, bool translucent) {
  for (const BoxDraw& b : frame.boxes)
    if (ofKind(b.opacity, translucent)) return true;
  for (const PlaneDraw& p : frame.planes)
    if (ofKind(p.opacity, translucent)) return true;
  return false;
}

void collectFaces(const Frame& frame, bool translucent, std::vector<SurfaceFace>& out) {
  out.clear();
  for (const BoxDraw& b : frame.boxes)
    if (ofKind(b.opacity, translucent)) addBoxFaces(b, out);
  for (const PlaneDraw& p : frame.planes)
    if (ofKind(p.opacity, translucent)) addPlaneFace(p, out);
}

SurfacePass::SurfacePass(bool translucent)
    : translucent_(translucent),
      program_(GLProgram::fromFiles("surface.vert.glsl", "surface.frag.glsl")) {
  glGenVertexArrays(1, &vao_);
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vertices_.id());
  const auto stride = static_cast<GLsizei>(kFloatsPerVertex * sizeof(float));
  const GLint sizes[5] = {3, 3, 2, 2, 4};
  std::size_t offset = 0;
  for (GLuint i = 0; i < 5; ++i) {
    glEnableVertexAttribArray(i);
    glVertexAttribPointer(i, sizes[i], GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<const void*>(offset * sizeof(float)));
    offset += static_cast<std::size_t>(sizes[i]);
  }
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  checkGLError("setting up the surface pass");
}

SurfacePass::~SurfacePass() { glDeleteVertexArrays(1, &vao_); }

void SurfacePass::draw(const Frame& frame, const Camera& camera, const RenderSpec& spec) {
  collectFaces(frame, translucent_, faces_);
  if (faces_.empty()) return;
  if (translucent_) {  // far faces first, so nearer ones blend over them
    const glm::vec3 eye = camera.eye;
    const auto distance2 = [&](const SurfaceFace& f) {
      const glm::vec3 d = f.corner + 0.5f * (f.a + f.b) - eye;
      return glm::dot(d, d);
    };
    std::stable_sort(faces_.begin(), faces_.end(), [&](const SurfaceFace& a, const SurfaceFace& b) {
      return distance2(a) > distance2(b);
    });
  }
  interleaved_.clear();
  for (const SurfaceFace& f : faces_) appendFace(f, interleaved_);
  glBindVertexArray(vao_);
  vertices_.upload(GL_ARRAY_BUFFER, interleaved_.data(), interleaved_.size() * sizeof(float));

  const glm::mat4 viewProjection = camera.projection * camera.view;
  const glm::vec3 light = unit(spec.lightDir, glm::vec3(0, 1, 0));
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(translucent_ ? GL_FALSE : GL_TRUE);
  glDisable(GL_CULL_FACE);
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(-1.0f, -1.0f);
  if (translucent_) {
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  }
  glUseProgram(program_.id());
  glUniformMatrix4fv(program_.uniform("u_viewProjection"), 1, GL_FALSE, &viewProjection[0][0]);
  glUniform3f(program_.uniform("u_eye"), camera.eye.x, camera.eye.y, camera.eye.z);
  glUniform3f(program_.uniform("u_light"), light.x, light.y, light.z);
  glUniform1i(program_.uniform("u_edges"), translucent_ ? 1 : 0);
  glUniform1f(program_.uniform("u_edgePixels"), kEdgePixels);
  glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(interleaved_.size() / kFloatsPerVertex));
  glBindVertexArray(0);
  glUseProgram(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  glDisable(GL_POLYGON_OFFSET_FILL);
  glDisable(GL_BLEND);
  glDepthMask(GL_TRUE);
  checkGLError(translucent_ ? "the surface pass (translucent)" : "the surface pass");
}

}  // namespace partsim
