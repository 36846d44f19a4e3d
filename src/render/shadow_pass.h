// shadow_pass.h — contact shadows (shaders/shadow.*.glsl): a soft dark disc on the ground
// under each particle, each sphere collider, each opaque box collider and each mesh vertex, darkest
// and smallest when the object touches the ground and fading out as it rises (gone at kFadeRadii
// radii above). Each disc is a real quad in the plane y = groundHeight (so perspective makes it the
// right ellipse), drawn instanced after the ground and before everything else, multiplying the
// ground's colour (no depth test needed: only the ground is there yet; no depth written).
// Drop shadows (RenderSpec::dropShadows): under each particle a second disc, straight below
// it at any height (the light of a vertical sun), darkest where the contact shadow has faded
// (it makes up the difference to a floor darkness): the contact shadow alone is gone at
// kFadeRadii radii, e.g. 0.6 m for a ball of 6 cm, so a cloud at 1.2 m would cast nothing.
// Drop discs overlap by their maximum, not their product (drawn into a single-sample layer,
// then applied once), so a dense cloud casts one even shadow instead of black blotches.
// Usage: ShadowPass pass; pass.draw(frame, camera, spec);  // right after GroundPass
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "core/frame.h"
#include "core/view.h"
#include "render/camera.h"
#include "render/gl_api.h"
#include "render/gl_buffer.h"
#include "render/gl_program.h"
#include "render/render_target.h"

namespace partsim {

class ShadowPass {
 public:
  // A shadow fades out completely once the gap under the object is this many radii (for a
  // mesh vertex: mesh edge lengths).
  static constexpr float kFadeRadii = 10.0f;

  ShadowPass();
  ~ShadowPass();
  ShadowPass(const ShadowPass&) = delete;
  ShadowPass& operator=(const ShadowPass&) = delete;

  // Two steps: prepare() chooses the frame's discs and draws the drop shadows into their own
  // layer (it binds that layer's framebuffer, and leaves framebuffer 0 bound); then, with the
  // target bound and its ground drawn, draw() draws the contact discs and applies the layer.
  // prepare() comes before the target's frame is begun: on llvmpipe a draw that samples a
  // texture drawn earlier in the same frame waits for the frame so far to be rasterised
  // (measurements: docs/notes-render-io.md#depth-cues-drop-shadows-and-drop-lines-issue-15).
  void prepare(const Frame& frame, const Camera& camera, const RenderSpec& spec);
  void draw(const Camera& camera, const RenderSpec& spec);
  // After prepare() (and after draw()): a rectangle holding every pixel of the target that draw()
  // will touch (the contact discs' and the drop discs' squares, 2 px wider; the viewport if one is
  // near or behind the eye).
  PixelRect footprint(const Camera& camera, const RenderSpec& spec) const;

  // How many contact discs the last draw() drew (objects too high, under the ground or beyond
  // its edge cast none), and how many drop-shadow discs.
  std::size_t lastDiscCount() const { return discs_.size() / 4; }
  std::size_t lastDropCount() const { return drops_.size() / 4; }

 private:
  // Appends the disc under a sphere of radius r centred at (x, y, z), if it casts one; `floor`:
  // the least darkness at any height (0: none beyond the fade height).
  void addSphere(float x, float y, float z, float r, float floor, const RenderSpec& spec,
                 const Camera& camera);
  // Appends the discs under an opaque box (a grid over its footprint).
  void addBox(const BoxDraw& b, const RenderSpec& spec, const Camera& camera);
  // Appends the disc at (x, z) under an object of size `size` whose underside is `gap` above
  // the ground, if it casts one: radius size * spread when touching, darkness `strength` then,
  // fading as (1 - t)^2 with t = gap / (kFadeRadii size); and a drop disc of the darkness
  // the contact disc lacks of `floor`, if any.
  void addDisc(float x, float gap, float z, float size, float spread, float strength, float floor,
               const RenderSpec& spec, const Camera& camera);

  void setDiscUniforms(const GLProgram& program, const Camera& camera,
                       const RenderSpec& spec) const;
  void drawContactDiscs(const Camera& camera, const RenderSpec& spec);
  void drawDropLayer(const Camera& camera, const RenderSpec& spec);
  void applyDropLayer();
  void ensureLayer(int width, int height);

  GLProgram program_;
  GLProgram dropProgram_;   // shadow.*.glsl with DROP_SHADOW: darkness into the layer
  GLProgram applyProgram_;  // drop_shadow_apply.*.glsl: colour *= 1 - the layer's darkness
  GLuint layerFbo_ = 0;     // the drop layer (ensureLayer): an R8 texture, one sample a pixel
  GLuint layerTexture_ = 0;
  int layerWidth_ = 0;
  int layerHeight_ = 0;
  GLuint vao_ = 0;
  GLuint emptyVao_ = 0;  // the full-screen triangle has no attributes
  StreamBuffer instances_;
  std::vector<float> discs_;  // x, z, disc radius, darkness per contact disc
  std::vector<float> drops_;  // the same per drop-shadow disc
  PixelRect dropRect_{};      // the drop discs' pixel rectangle (squaresRectangle of drops_)
  bool layerDrawn_ = false;   // prepare() drew the layer, draw() applies it
};

}  // namespace partsim
