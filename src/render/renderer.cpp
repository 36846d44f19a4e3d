// renderer.cpp — the frame: validate, the shadows' own layer (ShadowPass::prepare), the
// background (cleared and the ground drawn, or, while the camera stands still, copied in from
// a kept copy), then the passes the frame needs in a fixed order (shadows, meshes, opaque box
// and plane colliders, sphere colliders, particles, drop lines, trails, arrows, translucent
// boxes and planes: opaque first, the blended lines and translucent surfaces last), glFlush
// (submit) and glFinish (render, or the readback after a submit); readback resolves and
// copies. Each pass is made on first use and sets all the GL state it needs.
#include "render/renderer.h"

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "render/arrow_lines.h"
#include "render/camera.h"
#include "render/drop_lines.h"
#include "render/gl_api.h"
#include "render/gl_context.h"
#include "render/gl_program.h"
#include "render/ground_pass.h"
#include "render/mesh_pass.h"
#include "render/render_target.h"
#include "render/shadow_pass.h"
#include "render/sphere_pass.h"
#include "render/surface_pass.h"
#include "render/trail_pass.h"

namespace partsim {
namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// A pass made on first use, with its statistics.
template <class Pass>
struct LazyPass {
  PassStats stats;
  std::optional<Pass> pass;

  explicit LazyPass(const char* name) { stats.name = name; }

  // Makes the pass if needed (with `args`), then runs draw(pass) and counts it.
  template <class Draw, class... Args>
  void run(Draw&& draw, Args&&... args) {
    if (!pass) {
      const auto start = Clock::now();
      pass.emplace(std::forward<Args>(args)...);
      stats.setupSeconds += since(start);
      stats.created = true;
    }
    const auto start = Clock::now();
    draw(*pass);
    stats.seconds += since(start);
    ++stats.frames;
  }

  // A second step of the same frame's pass (after run()): timed, not counted again.
  template <class Draw>
  void runMore(Draw&& draw) {
    const auto start = Clock::now();
    draw(*pass);
    stats.seconds += since(start);
  }
};

// PARTSIM_FULL_RESTORE=1: the kept background is copied back whole every frame (A/B runs,
// the test that the rectangle changes no pixel).
bool fullRestoreWanted() {
  const char* env = std::getenv("PARTSIM_FULL_RESTORE");
  return env != nullptr && std::strcmp(env, "1") == 0;
}

bool anyTriangles(const Frame& frame) {
  for (const MeshDraw& m : frame.meshes)
    if (!m.indices.empty()) return true;
  return false;
}

bool anySegments(const Frame& frame) {
  for (const TrailDraw& t : frame.trails)
    for (std::size_t k = 0; k + 1 < t.offsets.size(); ++k)
      if (t.offsets[k + 1] >= t.offsets[k] + 2) return true;
  return false;
}

// Every field a pass reads from the camera is the same (the ground uses the target too).
bool sameCamera(const Camera& a, const Camera& b) {
  return a.view == b.view && a.projection == b.projection && a.eye == b.eye &&
         a.target == b.target && a.nearPlane == b.nearPlane && a.farPlane == b.farPlane &&
         a.width == b.width && a.height == b.height;
}

void validateFrame(const Frame& frame) {
  const std::size_t n = frame.particleCount();
  if (frame.positions.size() != 3 * n || frame.colors.size() != 3 * n) {
    throw RunError("render: frame " + std::to_string(frame.index) + " has " + std::to_string(n) +
                   " radii but " + std::to_string(frame.positions.size()) + " position and " +
                   std::to_string(frame.colors.size()) +
                   " colour values (expected 3 per particle)");
  }
  validateMeshes(frame);
  validateTrails(frame);
  for (const ArrowDraw& a : frame.arrows)
    if (!(a.width >= 0.0f && a.width < 1e4f))
      throw RunError("render: frame " + std::to_string(frame.index) +
                     ": an arrow's width must be a number of pixels >= 0, got " +
                     std::to_string(a.width));
}

}  // namespace

struct Renderer::Impl {
  // Declaration order matters: the context is created first and destroyed last.
  std::unique_ptr<GLContext> context;
  RenderSpec spec;
  Camera camera;
  std::unique_ptr<RenderTarget> target;
  LazyPass<GroundPass> ground{"ground"};
  LazyPass<ShadowPass> shadows{"shadows"};
  LazyPass<MeshPass> meshes{"meshes"};
  LazyPass<SurfacePass> surfaces{"surfaces"};  // opaque box and plane colliders
  LazyPass<SpherePass> spheres{"spheres"};     // sphere colliders
  LazyPass<SpherePass> particles{"particles"};
  LazyPass<TrailPass> dropLines{"drop lines"};  // depth cues (RenderSpec::dropLines)
  LazyPass<TrailPass> trails{"trails"};
  LazyPass<TrailPass> arrows{"arrows"};              // velocity and force arrows, as trail lines
  LazyPass<SurfacePass> translucent{"translucent"};  // translucent box and plane colliders
  PassStats finish;
  PassStats background;    // copies of the kept background (drawBackground)
  bool submitted = false;  // a frame was submitted and not waited for yet
  // Where the last frame drew over its background (frameFootprint): the part of the target the
  // next restore copies back. The whole viewport until a frame is drawn and says less.
  PixelRect drawnOver;
  // What the next readback resolves: every part of the target that may differ from what the
  // last resolve saw (the union of the restored frames' old and new rectangles since then).
  PixelRect toResolve;
  const bool fullRestore = fullRestoreWanted();
  std::optional<Camera> lastCamera;    // the previous frame's
  std::optional<Camera> keptCamera;    // the camera of the kept background, if one is kept
  std::vector<float> sphereArrays[3];  // the colliders as positions, colours, radii
  Frame dropLineFrame;                 // its one trail set: the drop lines (drop_lines.h)
  std::vector<TrailDraw> arrowSets;    // the frame's arrows as lines (render/arrow_lines.h)

  Impl(const RenderSpec& s, const CameraSpec& c)
      : context(createGLContext(s.gl)), spec(s), camera(makeCamera(c, s.width, s.height)) {
    target = std::make_unique<RenderTarget>(s.width, s.height, s.msaa);
    drawnOver = {0, 0, s.width, s.height};
    toResolve = drawnOver;
    finish.name = "finish";
    finish.created = true;
    background.name = "background";
    checkGLError("creating the renderer");
  }

  ~Impl() {
    context->makeCurrent();  // GL objects belong to this context, whichever thread we are on
    translucent.pass.reset();
    arrows.pass.reset();
    trails.pass.reset();
    dropLines.pass.reset();
    particles.pass.reset();
    spheres.pass.reset();
    surfaces.pass.reset();
    meshes.pass.reset();
    shadows.pass.reset();
    ground.pass.reset();
    target.reset();
  }

  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  bool groundShown() const {
    return spec.ground && spec.groundExtent > 0.0f && spec.groundTile > 0.0f;
  }

  // The clear to the background colour and the ground: what every frame starts from. While the
  // camera stands still it is the same picture, so from the second frame with an unchanged
  // camera on it is kept (every sample of colour and depth) and copied in instead of drawn:
  // the same bits, at less cost than the ground's multisampled fill on llvmpipe (measurements:
  // docs/notes-render-io.md#renderercpp-render_targetcpp). Only the rectangle the previous
  // frame drew over (`lastDrawn`) is copied: outside it the target still holds the background.
  // Returns whether the background was copied back (then the target differs from the previous
  // frame only inside `lastDrawn` and this frame's rectangle).
  bool drawBackground(const PixelRect& lastDrawn) {
    if (keptCamera && sameCamera(*keptCamera, camera)) {
      const auto start = Clock::now();
      target->restoreBackground(lastDrawn);
      background.seconds += since(start);
      ++background.frames;
      background.created = true;
      glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_FALSE);
      lastCamera = camera;
      return true;
    }
    keptCamera.reset();
    // Alpha stays 1 everywhere: the clear writes it, the passes never do (alpha-to-coverage
    // would otherwise leave partial alpha on antialiased sphere edges).
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glDepthMask(GL_TRUE);
    glClearColor(spec.background[0], spec.background[1], spec.background[2], 1.0f);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    checkGLError("clearing the frame");
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_FALSE);
    if (groundShown()) ground.run([&](GroundPass& p) { p.draw(camera, spec); });
    // Without the ground the clear alone is left, which llvmpipe does faster than a copy.
    if (groundShown() && lastCamera && sameCamera(*lastCamera, camera)) {
      target->saveBackground();
      keptCamera = camera;
    }
    lastCamera = camera;
    return false;
  }

  // A rectangle holding every pixel this frame's passes draw over the background: the particles'
  // and the shadows' footprints when they are all it has; otherwise, or with
  // PARTSIM_FULL_RESTORE=1, the viewport.
  PixelRect frameFootprint(const Frame& frame, bool shadowsDrawn) const {
    const PixelRect all{0, 0, camera.width, camera.height};
    const bool onlyParticles = !anyTriangles(frame) && !anySurfaces(frame, false) &&
                               !anySurfaces(frame, true) && frame.spheres.empty() &&
                               !anySegments(frame) && frame.arrows.empty() &&
                               !(spec.dropLines && groundShown() && frame.particleCount() > 0);
    if (fullRestore || !onlyParticles) return all;
    PixelRect r{0, 0, 0, 0};
    if (shadowsDrawn) r = shadows.pass->footprint(camera, spec);
    if (frame.particleCount() > 0)
      r = unite(r, particles.pass->footprint(frame.positions.data(), frame.radii.data(),
                                             frame.particleCount(), camera, spec));
    return r;
  }

  // The drop lines of the frame's particles; the pass runs only when there is one.
  void drawDropLines(const Frame& frame) {
    dropLineFrame.trails.resize(1);
    partsim::dropLines(frame, spec, dropLineFrame.trails[0]);
    if (dropLineFrame.trails[0].offsets.size() < 2) return;
    dropLines.run([&](TrailPass& p) { p.draw(dropLineFrame, camera, spec); });
  }

  void drawColliders(SpherePass& pass, const Frame& frame) {
    for (auto& a : sphereArrays) a.clear();
    for (const SphereDraw& s : frame.spheres) {
      sphereArrays[0].insert(sphereArrays[0].end(), s.center.begin(), s.center.end());
      sphereArrays[1].insert(sphereArrays[1].end(), s.color.begin(), s.color.end());
      sphereArrays[2].push_back(s.radius);
    }
    pass.drawSpheres(sphereArrays[0].data(), sphereArrays[1].data(), sphereArrays[2].data(),
                     frame.spheres.size(), camera, spec);
  }
};

Renderer::Renderer(const RenderSpec& spec, const CameraSpec& camera)
    : impl_(std::make_unique<Impl>(spec, camera)) {}

Renderer::~Renderer() = default;

void Renderer::setCamera(const CameraSpec& camera) {
  impl_->camera = makeCamera(camera, impl_->spec.width, impl_->spec.height);
}

void Renderer::render(const Frame& frame) {
  submit(frame);
  waitSubmitted();
}

void Renderer::submit(const Frame& frame) {
  Impl& m = *impl_;
  validateFrame(frame);
  m.context->makeCurrent();
  const Camera& cam = m.camera;
  const RenderSpec& spec = m.spec;
  const int samples = m.target->samples();
  const bool casters = frame.particleCount() > 0 || !frame.spheres.empty() || anyTriangles(frame) ||
                       anySurfaces(frame, false);
  const bool shadows = m.groundShown() && spec.shadows && casters && cam.eye.y > spec.groundHeight;
  // The shadows' own layer first (ShadowPass::prepare), then the target's frame.
  if (shadows) m.shadows.run([&](ShadowPass& p) { p.prepare(frame, cam, spec); });
  const PixelRect before = m.drawnOver;
  const PixelRect all{0, 0, cam.width, cam.height}, pending = m.toResolve;
  m.drawnOver = m.toResolve = all;  // until this frame is drawn: it may not be
  m.target->bindForDrawing();
  const bool restored = m.drawBackground(before);
  if (shadows) m.shadows.runMore([&](ShadowPass& p) { p.draw(cam, spec); });
  if (anyTriangles(frame)) m.meshes.run([&](MeshPass& p) { p.draw(frame, cam, spec); });
  if (anySurfaces(frame, false))
    m.surfaces.run([&](SurfacePass& p) { p.draw(frame, cam, spec); }, false);
  if (!frame.spheres.empty()) {
    m.spheres.run([&](SpherePass& p) { m.drawColliders(p, frame); }, samples, SpherePass::kMatte);
  }
  if (frame.particleCount() > 0) {
    m.particles.run([&](SpherePass& p) { p.draw(frame, cam, spec); }, samples);
  }
  if (spec.dropLines && m.groundShown() && frame.particleCount() > 0) m.drawDropLines(frame);
  if (anySegments(frame)) m.trails.run([&](TrailPass& p) { p.draw(frame, cam, spec); });
  if (!frame.arrows.empty()) {
    arrowLines(frame.arrows, cam.eye, m.arrowSets);
    if (!m.arrowSets.empty())
      m.arrows.run([&](TrailPass& p) { p.drawSets(m.arrowSets, cam, spec); });
  }
  if (anySurfaces(frame, true))
    m.translucent.run([&](SurfacePass& p) { p.draw(frame, cam, spec); }, true);
  m.drawnOver = m.frameFootprint(frame, shadows);
  m.toResolve = restored ? unite(pending, unite(before, m.drawnOver)) : all;

  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glFlush();  // llvmpipe starts rasterising now, on its own threads
  checkGLError("submitting the frame");
  m.submitted = true;
}

void Renderer::waitSubmitted() {
  Impl& m = *impl_;
  if (!m.submitted) return;
  m.context->makeCurrent();
  const auto start = Clock::now();
  glFinish();
  m.finish.seconds += since(start);
  ++m.finish.frames;
  m.submitted = false;
  checkGLError("finishing the frame");
}

void Renderer::readback(Image& out) {
  waitSubmitted();
  impl_->context->makeCurrent();
  impl_->target->readback(out, impl_->toResolve);
  impl_->toResolve = {0, 0, 0, 0};
}

std::vector<PassStats> Renderer::passStats() const {
  const Impl& m = *impl_;
  return {m.background,     m.ground.stats,  m.shadows.stats,     m.meshes.stats,
          m.surfaces.stats, m.spheres.stats, m.particles.stats,   m.dropLines.stats,
          m.trails.stats,   m.arrows.stats,  m.translucent.stats, m.finish};
}

std::string Renderer::description() const { return impl_->context->description(); }

}  // namespace partsim
