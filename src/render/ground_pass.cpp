// ground_pass.cpp — one 4-vertex strip with the checker computed per pixel.
#include "render/ground_pass.h"

#include <cmath>

namespace partsim {

GroundPass::GroundPass() : program_(GLProgram::fromFiles("ground.vert.glsl", "ground.frag.glsl")) {
  glGenVertexArrays(1, &vao_);
  checkGLError("setting up the ground pass");
}

GroundPass::~GroundPass() { glDeleteVertexArrays(1, &vao_); }

void GroundPass::draw(const Camera& camera, const RenderSpec& spec) {
  if (!spec.ground || !(spec.groundExtent > 0.0f) || !(spec.groundTile > 0.0f)) return;
  glm::vec3 light(spec.lightDir[0], spec.lightDir[1], spec.lightDir[2]);
  const float len = glm::length(light);
  light = len > 0.0f && std::isfinite(len) ? light / len : glm::vec3(0, 1, 0);
  const glm::mat4 viewProjection = camera.projection * camera.view;

  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glUseProgram(program_.id());
  glUniformMatrix4fv(program_.uniform("u_viewProjection"), 1, GL_FALSE, &viewProjection[0][0]);
  glUniform2f(program_.uniform("u_center"), camera.target.x, camera.target.z);
  glUniform1f(program_.uniform("u_extent"), spec.groundExtent);
  glUniform1f(program_.uniform("u_height"), spec.groundHeight);
  glUniform1f(program_.uniform("u_tile"), spec.groundTile);
  glUniform3fv(program_.uniform("u_colorA"), 1, spec.groundColorA.data());
  glUniform3fv(program_.uniform("u_colorB"), 1, spec.groundColorB.data());
  glUniform3fv(program_.uniform("u_background"), 1, spec.background.data());
  glUniform3f(program_.uniform("u_light"), light.x, light.y, light.z);
  glBindVertexArray(vao_);
  glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  glBindVertexArray(0);
  glUseProgram(0);
  checkGLError("the ground pass");
}

}  // namespace partsim
