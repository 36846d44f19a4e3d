// shadow_pass.cpp — one disc per shadow-casting object, chosen and sized on the CPU in the
// frame's order (particles, sphere colliders, opaque boxes' footprints, mesh vertices), drawn
// in one instanced call.
#include "render/shadow_pass.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/error.h"

namespace partsim {
namespace {

// Darkness at the centre of the disc under an object resting on the ground (1: black).
constexpr float kSphereDarkness = 0.7f;
constexpr float kMeshDarkness = 0.2f;  // per vertex; neighbouring vertices' discs overlap
// Disc radius on the ground, in radii (mesh: edge lengths), for an object touching the ground;
// it grows by half as the object rises to the fade height.
constexpr float kSphereSpread = 2.0f;
constexpr float kMeshSpread = 1.5f;
// An opaque box's footprint is covered by a grid of discs, at most this many a side, each
// this dark at its centre (they overlap: the ground under the box is darker, but hidden).
constexpr int kBoxCells = 12;
constexpr float kBoxDarkness = 0.35f;
// Discs fainter than this change no pixel by more than about one level: not drawn.
constexpr float kInvisible = 1.0f / 255.0f;
// Drop shadows (RenderSpec::dropShadows): a particle's shadow is never fainter than this, at
// any height (its size stops growing at the fade height: kSphereSpread * 1.5 radii).
constexpr float kDropDarkness = 0.5f;

// The pixel rectangle that holds every square of `squares` (x, z, half side, darkness each, in
// the plane y = groundHeight), with a margin of 2 px; the whole viewport if a corner is near or
// behind the eye; empty for none. The drop layer's clear and full-screen pass are confined to
// the drop discs' one.
PixelRect squaresRectangle(const std::vector<float>& squares, const Camera& camera,
                           const RenderSpec& spec) {
  const PixelRect all{0, 0, camera.width, camera.height};
  const glm::mat4 viewProjection = camera.projection * camera.view;
  float lo[2] = {1e30f, 1e30f}, hi[2] = {-1e30f, -1e30f};
  for (std::size_t d = 0; d < squares.size(); d += 4) {
    const float x = squares[d], z = squares[d + 1], r = squares[d + 2];
    for (const float sx : {-r, r})
      for (const float sz : {-r, r}) {
        const glm::vec4 c = viewProjection * glm::vec4(x + sx, spec.groundHeight, z + sz, 1.0f);
        if (!(c.w > camera.nearPlane)) return all;
        const float px[2] = {(c.x / c.w * 0.5f + 0.5f) * static_cast<float>(camera.width),
                             (c.y / c.w * 0.5f + 0.5f) * static_cast<float>(camera.height)};
        for (int k = 0; k < 2; ++k) {
          lo[k] = std::min(lo[k], px[k]);
          hi[k] = std::max(hi[k], px[k]);
        }
      }
  }
  const float size[2] = {static_cast<float>(camera.width), static_cast<float>(camera.height)};
  GLint a[2], b[2];
  for (int k = 0; k < 2; ++k) {
    a[k] = static_cast<GLint>(std::clamp(std::floor(lo[k]) - 2.0f, 0.0f, size[k]));
    b[k] = static_cast<GLint>(std::clamp(std::ceil(hi[k]) + 2.0f, 0.0f, size[k]));
  }
  return {a[0], a[1], b[0] - a[0], b[1] - a[1]};
}

}  // namespace

ShadowPass::ShadowPass()
    : program_(GLProgram::fromFiles("shadow.vert.glsl", "shadow.frag.glsl")),
      dropProgram_(GLProgram::fromFiles("shadow.vert.glsl", "shadow.frag.glsl", "DROP_SHADOW")),
      applyProgram_(
          GLProgram::fromFiles("drop_shadow_apply.vert.glsl", "drop_shadow_apply.frag.glsl")) {
  glGenVertexArrays(1, &emptyVao_);
  glGenVertexArrays(1, &vao_);
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, instances_.id());
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, 0, nullptr);
  glVertexAttribDivisor(0, 1);
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  checkGLError("setting up the shadow pass");
}

ShadowPass::~ShadowPass() {
  glDeleteFramebuffers(1, &layerFbo_);  // zero names are ignored
  glDeleteTextures(1, &layerTexture_);
  glDeleteVertexArrays(1, &vao_);
  glDeleteVertexArrays(1, &emptyVao_);
}

void ShadowPass::addDisc(float x, float gap, float z, float size, float spread, float strength,
                         float floor, const RenderSpec& spec, const Camera& camera) {
  // Written so that NaN input casts nothing.
  if (!(size > 0.0f) || std::isnan(gap)) return;
  const float fade = kFadeRadii * size;
  const bool contact = gap < fade;
  if (!contact && !(floor > 0.0f)) return;  // too high for a contact shadow, no drop shadow
  const float t = contact ? std::max(gap, 0.0f) / fade : 1.0f;  // 0 on the ground, 1 faded
  const float darkness = contact ? strength * (1.0f - t) * (1.0f - t) : 0.0f;
  const float radius = size * spread * (1.0f + 0.5f * t);  // spreads as it rises
  // Beyond the ground's edge (it fades into the background there) nothing shows.
  const float dx = x - camera.target.x, dz = z - camera.target.z;
  if (!(std::sqrt(dx * dx + dz * dz) - radius < spec.groundExtent)) return;
  if (darkness > kInvisible) discs_.insert(discs_.end(), {x, z, radius, darkness});
  // The drop shadow makes up what the contact shadow lacks of `floor` (none near the ground).
  if (floor - darkness > kInvisible) drops_.insert(drops_.end(), {x, z, radius, floor - darkness});
}

void ShadowPass::addSphere(float x, float y, float z, float r, float floor, const RenderSpec& spec,
                           const Camera& camera) {
  if (!(y + r > spec.groundHeight)) return;  // wholly under the ground (or NaN)
  addDisc(x, y - r - spec.groundHeight, z, r, kSphereSpread, kSphereDarkness, floor, spec, camera);
}

void ShadowPass::addBox(const BoxDraw& b, const RenderSpec& spec, const Camera& camera) {
  // Its footprint on the ground as a grid of square cells, a disc of the cell's size in each
  // (like the vertices of a flat sheet at the height of the box's underside).
  if (!(b.max[1] > spec.groundHeight)) return;  // wholly under the ground (or NaN)
  const float wx = b.max[0] - b.min[0], wz = b.max[2] - b.min[2];
  if (!(wx > 0.0f && wz > 0.0f)) return;
  const float cell = std::max({wx / kBoxCells, wz / kBoxCells, std::min(wx, wz) / 4.0f});
  const int nx = std::max(1, static_cast<int>(std::ceil(wx / cell)));
  const int nz = std::max(1, static_cast<int>(std::ceil(wz / cell)));
  const float gap = std::max(b.min[1], spec.groundHeight) - spec.groundHeight;
  for (int i = 0; i < nx; ++i)
    for (int k = 0; k < nz; ++k) {
      const float x = b.min[0] + (static_cast<float>(i) + 0.5f) * wx / static_cast<float>(nx);
      const float z = b.min[2] + (static_cast<float>(k) + 0.5f) * wz / static_cast<float>(nz);
      addDisc(x, gap, z, cell, kMeshSpread, kBoxDarkness, 0.0f, spec, camera);
    }
}

void ShadowPass::prepare(const Frame& frame, const Camera& camera, const RenderSpec& spec) {
  discs_.clear();
  drops_.clear();
  layerDrawn_ = false;
  if (camera.eye.y <= spec.groundHeight) return;  // the ground is seen from below
  const std::size_t n = frame.particleCount();
  const float dropFloor = spec.dropShadows ? kDropDarkness : 0.0f;  // particles only
  for (std::size_t i = 0; i < n; ++i) {
    const float* x = &frame.positions[3 * i];
    addSphere(x[0], x[1], x[2], frame.radii[i], dropFloor, spec, camera);
  }
  for (const SphereDraw& s : frame.spheres) {
    addSphere(s.center[0], s.center[1], s.center[2], s.radius, 0.0f, spec, camera);
  }
  for (const BoxDraw& b : frame.boxes)
    if (!(b.opacity < 1.0f)) addBox(b, spec, camera);
  for (const MeshDraw& mesh : frame.meshes) {
    // A vertex stands for a patch about one edge across: its "radius" is the mean edge length.
    const std::size_t triangles = mesh.indices.size() / 3;
    if (triangles == 0) continue;
    const float* p = mesh.positions.data();
    double edges = 0.0;
    for (std::size_t t = 0; t < triangles; ++t) {
      for (int e = 0; e < 3; ++e) {
        const float* a = p + 3 * mesh.indices[3 * t + static_cast<std::size_t>(e)];
        const float* b = p + 3 * mesh.indices[3 * t + static_cast<std::size_t>((e + 1) % 3)];
        const float ex = a[0] - b[0], ey = a[1] - b[1], ez = a[2] - b[2];
        edges += std::sqrt(ex * ex + ey * ey + ez * ez);
      }
    }
    const auto r = static_cast<float>(edges / (3.0 * static_cast<double>(triangles)));
    const std::size_t vertices = mesh.positions.size() / 3;
    for (std::size_t v = 0; v < vertices; ++v) {
      // A vertex is a point on a thin sheet: its gap is its height above the ground.
      if (!(p[3 * v + 1] > spec.groundHeight)) continue;  // under the ground (or NaN)
      addDisc(p[3 * v], p[3 * v + 1] - spec.groundHeight, p[3 * v + 2], r, kMeshSpread,
              kMeshDarkness, 0.0f, spec, camera);
    }
  }
  if (!drops_.empty()) drawDropLayer(camera, spec);
}

PixelRect ShadowPass::footprint(const Camera& camera, const RenderSpec& spec) const {
  const PixelRect contact = squaresRectangle(discs_, camera, spec);
  return drops_.empty() ? contact : unite(contact, dropRect_);  // dropRect_: this frame's
}

void ShadowPass::draw(const Camera& camera, const RenderSpec& spec) {
  drawContactDiscs(camera, spec);
  if (layerDrawn_) applyDropLayer();
}

void ShadowPass::setDiscUniforms(const GLProgram& program, const Camera& camera,
                                 const RenderSpec& spec) const {
  const glm::mat4 viewProjection = camera.projection * camera.view;
  glUseProgram(program.id());
  glUniformMatrix4fv(program.uniform("u_viewProjection"), 1, GL_FALSE, &viewProjection[0][0]);
  glUniform1f(program.uniform("u_height"), spec.groundHeight);
  glUniform2f(program.uniform("u_center"), camera.target.x, camera.target.z);
  glUniform1f(program.uniform("u_extent"), spec.groundExtent);
}

void ShadowPass::drawContactDiscs(const Camera& camera, const RenderSpec& spec) {
  const std::size_t count = discs_.size() / 4;
  if (count == 0) return;

  glBindVertexArray(vao_);
  instances_.upload(GL_ARRAY_BUFFER, discs_.data(), discs_.size() * sizeof(float));
  glDisable(GL_DEPTH_TEST);
  glDepthMask(GL_FALSE);
  glEnable(GL_BLEND);
  // Soft discs need no multisampling (their edges fade to nothing), so it is off: it would
  // only add rasterisation work. (measurements: docs/notes-render-io.md#shadow_passcpp)
  glDisable(GL_MULTISAMPLE);
  glBlendFunc(GL_ZERO, GL_SRC_COLOR);  // destination *= (1 - darkness)
  setDiscUniforms(program_, camera, spec);
  glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(count));
  glBindVertexArray(0);
  glUseProgram(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  glDisable(GL_BLEND);
  glEnable(GL_MULTISAMPLE);
  glDepthMask(GL_TRUE);
  glEnable(GL_DEPTH_TEST);
  checkGLError("the shadow pass");
}

// The drop layer: one R8 texture of the viewport's size, single-sampled (every sample of a pixel
// gets the same darkness: the discs are drawn without multisampling), made on first use.
void ShadowPass::ensureLayer(int width, int height) {
  if (layerFbo_ != 0 && layerWidth_ == width && layerHeight_ == height) return;
  if (layerTexture_ == 0) glGenTextures(1, &layerTexture_);
  if (layerFbo_ == 0) glGenFramebuffers(1, &layerFbo_);
  glBindTexture(GL_TEXTURE_2D, layerTexture_);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, width, height, 0, GL_RED, GL_UNSIGNED_BYTE, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);  // no mipmaps: complete
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glBindTexture(GL_TEXTURE_2D, 0);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, layerFbo_);
  glFramebufferTexture2D(GL_DRAW_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, layerTexture_,
                         0);
  if (glCheckFramebufferStatus(GL_DRAW_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw RunError("shadow pass: the drop-shadow layer's framebuffer is incomplete");
  layerWidth_ = width;
  layerHeight_ = height;
  checkGLError("making the drop-shadow layer");
}

// 1. The layer is cleared to 0 (no darkness) inside the drop rectangle. 2. Each disc writes
// its darkness to it, blended by GL_MAX: where discs overlap the darkest wins (a cloud's
// shadow is one shadow, not the product of hundreds). The layer has one sample a pixel, as
// many as a disc drawn without multisampling sets, so applying it gives the target the
// values it would get if the darkness were kept in its own samples, at a quarter of the
// writes with 4x MSAA.
void ShadowPass::drawDropLayer(const Camera& camera, const RenderSpec& spec) {
  dropRect_ = squaresRectangle(drops_, camera, spec);
  if (dropRect_[2] <= 0 || dropRect_[3] <= 0) return;  // all off-screen
  ensureLayer(camera.width, camera.height);
  glBindFramebuffer(GL_FRAMEBUFFER, layerFbo_);
  glViewport(0, 0, camera.width, camera.height);
  glEnable(GL_SCISSOR_TEST);
  glScissor(dropRect_[0], dropRect_[1], dropRect_[2], dropRect_[3]);
  glDisable(GL_DEPTH_TEST);
  glDepthMask(GL_FALSE);
  glDisable(GL_MULTISAMPLE);
  glColorMask(GL_TRUE, GL_FALSE, GL_FALSE, GL_FALSE);
  glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  glEnable(GL_BLEND);
  glBlendEquation(GL_MAX);
  glBindVertexArray(vao_);
  instances_.upload(GL_ARRAY_BUFFER, drops_.data(), drops_.size() * sizeof(float));
  setDiscUniforms(dropProgram_, camera, spec);
  glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(drops_.size() / 4));
  glBlendEquation(GL_FUNC_ADD);
  glBindVertexArray(0);
  glUseProgram(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_BLEND);
  glEnable(GL_MULTISAMPLE);
  glDepthMask(GL_TRUE);
  glEnable(GL_DEPTH_TEST);
  checkGLError("the shadow pass (drop-shadow layer)");
  layerDrawn_ = true;
}

// One full-screen triangle, confined to the drop rectangle: colour *= (1 - the layer's
// darkness); alpha is not written (it stays 1).
void ShadowPass::applyDropLayer() {
  glEnable(GL_SCISSOR_TEST);
  glScissor(dropRect_[0], dropRect_[1], dropRect_[2], dropRect_[3]);
  glDisable(GL_DEPTH_TEST);
  glDepthMask(GL_FALSE);
  glDisable(GL_MULTISAMPLE);  // every sample of a pixel gets its one darkness
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_FALSE);
  glEnable(GL_BLEND);
  glBlendFunc(GL_ZERO, GL_ONE_MINUS_SRC_ALPHA);
  glUseProgram(applyProgram_.id());
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, layerTexture_);
  glUniform1i(applyProgram_.uniform("u_layer"), 0);
  glBindVertexArray(emptyVao_);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glBindTexture(GL_TEXTURE_2D, 0);
  glBindVertexArray(0);
  glUseProgram(0);
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_BLEND);
  glEnable(GL_MULTISAMPLE);
  glDepthMask(GL_TRUE);
  glEnable(GL_DEPTH_TEST);
  checkGLError("the shadow pass (drop shadows)");
  layerDrawn_ = false;
}

}  // namespace partsim
