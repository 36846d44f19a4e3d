// mesh_pass.cpp — smooth normals on the CPU, then one indexed draw per mesh from a shared
// vertex and index buffer (glDrawElementsBaseVertex, so the indices upload unchanged).
#include "render/mesh_pass.h"

#include <cmath>
#include <string>

#include "core/error.h"

namespace partsim {
namespace {

glm::vec3 unit(const Vec3f& v, const glm::vec3& fallback) {
  const glm::vec3 g(v[0], v[1], v[2]);
  const float len = glm::length(g);
  return len > 0.0f && std::isfinite(len) ? g / len : fallback;
}

}  // namespace

void validateMeshes(const Frame& frame) {
  for (std::size_t m = 0; m < frame.meshes.size(); ++m) {
    const MeshDraw& mesh = frame.meshes[m];
    const std::string where =
        "render: frame " + std::to_string(frame.index) + ", mesh " + std::to_string(m) + ": ";
    if (mesh.positions.size() % 3 != 0) {
      throw RunError(where + std::to_string(mesh.positions.size()) +
                     " position values (expected 3 per vertex)");
    }
    if (mesh.indices.size() % 3 != 0) {
      throw RunError(where + std::to_string(mesh.indices.size()) +
                     " indices (expected 3 per triangle)");
    }
    const std::size_t vertices = mesh.positions.size() / 3;
    if (vertices > static_cast<std::size_t>(1) << 30 ||
        mesh.indices.size() > static_cast<std::size_t>(1) << 30) {
      throw RunError(where + "too many vertices or triangles");
    }
    for (std::size_t i = 0; i < mesh.indices.size(); ++i) {
      if (mesh.indices[i] >= vertices) {
        throw RunError(where + "index " + std::to_string(i) + " is " +
                       std::to_string(mesh.indices[i]) + " but the mesh has " +
                       std::to_string(vertices) + " vertices");
      }
    }
  }
}

void accumulateNormals(const MeshDraw& mesh, std::vector<float>& out) {
  out.assign(mesh.positions.size(), 0.0f);
  const float* x = mesh.positions.data();
  const std::size_t triangles = mesh.indices.size() / 3;
  for (std::size_t t = 0; t < triangles; ++t) {
    const std::uint32_t i[3] = {mesh.indices[3 * t], mesh.indices[3 * t + 1],
                                mesh.indices[3 * t + 2]};
    const glm::vec3 a(x[3 * i[0]], x[3 * i[0] + 1], x[3 * i[0] + 2]);
    const glm::vec3 b(x[3 * i[1]], x[3 * i[1] + 1], x[3 * i[1] + 2]);
    const glm::vec3 c(x[3 * i[2]], x[3 * i[2] + 1], x[3 * i[2] + 2]);
    // |(b - a) x (c - a)| = 2 * area: summing these weights each face by its area.
    const glm::vec3 n = glm::cross(b - a, c - a);
    for (const std::uint32_t v : i) {
      out[3 * v] += n.x;
      out[3 * v + 1] += n.y;
      out[3 * v + 2] += n.z;
    }
  }
}

MeshPass::MeshPass() : program_(GLProgram::fromFiles("mesh.vert.glsl", "mesh.frag.glsl")) {
  glGenVertexArrays(1, &vao_);
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vertices_.id());
  const auto stride = static_cast<GLsizei>(6 * sizeof(float));
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride,
                        reinterpret_cast<const void*>(3 * sizeof(float)));
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, indices_.id());  // recorded in the vertex array
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  checkGLError("setting up the mesh pass");
}

MeshPass::~MeshPass() { glDeleteVertexArrays(1, &vao_); }

void MeshPass::draw(const Frame& frame, const Camera& camera, const RenderSpec& spec) {
  // One vertex buffer and one index buffer for all meshes.
  std::size_t vertexCount = 0, indexCount = 0;
  for (const MeshDraw& mesh : frame.meshes) {
    if (mesh.indices.empty()) continue;
    vertexCount += mesh.positions.size() / 3;
    indexCount += mesh.indices.size();
  }
  if (indexCount == 0) return;

  interleaved_.resize(6 * vertexCount);
  float* out = interleaved_.data();
  for (const MeshDraw& mesh : frame.meshes) {
    if (mesh.indices.empty()) continue;
    accumulateNormals(mesh, normals_);
    const std::size_t n = mesh.positions.size() / 3;
    for (std::size_t v = 0; v < n; ++v, out += 6) {
      for (int k = 0; k < 3; ++k) {
        out[k] = mesh.positions[3 * v + k];
        out[3 + k] = normals_[3 * v + k];
      }
    }
  }
  glBindVertexArray(vao_);  // so the element-buffer binding below lands in it
  vertices_.upload(GL_ARRAY_BUFFER, interleaved_.data(), interleaved_.size() * sizeof(float));
  indices_.reserve(GL_ELEMENT_ARRAY_BUFFER, indexCount * sizeof(std::uint32_t));
  std::size_t at = 0;
  for (const MeshDraw& mesh : frame.meshes) {
    if (mesh.indices.empty()) continue;
    const std::size_t bytes = mesh.indices.size() * sizeof(std::uint32_t);
    glBufferSubData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLintptr>(at),
                    static_cast<GLsizeiptr>(bytes), mesh.indices.data());
    at += bytes;
  }

  const glm::mat4 viewProjection = camera.projection * camera.view;
  const glm::vec3 light = unit(spec.lightDir, glm::vec3(0, 1, 0));
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glDisable(GL_CULL_FACE);
  glUseProgram(program_.id());
  glUniformMatrix4fv(program_.uniform("u_viewProjection"), 1, GL_FALSE, &viewProjection[0][0]);
  glUniform3f(program_.uniform("u_eye"), camera.eye.x, camera.eye.y, camera.eye.z);
  glUniform3f(program_.uniform("u_light"), light.x, light.y, light.z);
  const GLint front = program_.uniform("u_frontColor");
  const GLint back = program_.uniform("u_backColor");
  std::size_t baseVertex = 0, firstIndex = 0;
  for (const MeshDraw& mesh : frame.meshes) {
    if (mesh.indices.empty()) continue;
    glUniform3fv(front, 1, mesh.frontColor.data());
    glUniform3fv(back, 1, mesh.backColor.data());
    glDrawElementsBaseVertex(GL_TRIANGLES, static_cast<GLsizei>(mesh.indices.size()),
                             GL_UNSIGNED_INT,
                             reinterpret_cast<const void*>(firstIndex * sizeof(std::uint32_t)),
                             static_cast<GLint>(baseVertex));
    baseVertex += mesh.positions.size() / 3;
    firstIndex += mesh.indices.size();
  }
  glBindVertexArray(0);
  glUseProgram(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  checkGLError("the mesh pass");
}

}  // namespace partsim
