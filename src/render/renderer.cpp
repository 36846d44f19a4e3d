// renderer.cpp — the frame: clear to the background, ground pass, sphere pass, glFinish;
// readback resolves and copies. All GL state the passes need is set by the passes.
#include "render/renderer.h"

#include "render/camera.h"
#include "render/gl_api.h"
#include "render/gl_context.h"
#include "render/gl_program.h"
#include "render/ground_pass.h"
#include "render/render_target.h"
#include "render/sphere_pass.h"

namespace partsim {

struct Renderer::Impl {
  // Declaration order matters: the context is created first and destroyed last.
  std::unique_ptr<GLContext> context;
  RenderSpec spec;
  Camera camera;
  std::unique_ptr<RenderTarget> target;
  std::unique_ptr<GroundPass> ground;
  std::unique_ptr<SpherePass> spheres;

  Impl(const RenderSpec& s, const CameraSpec& c)
      : context(createGLContext()), spec(s), camera(makeCamera(c, s.width, s.height)) {
    target = std::make_unique<RenderTarget>(s.width, s.height, s.msaa);
    ground = std::make_unique<GroundPass>();
    spheres = std::make_unique<SpherePass>(target->samples());
    checkGLError("creating the renderer");
  }

  ~Impl() {
    context->makeCurrent();  // GL objects belong to this context, whichever thread we are on
    spheres.reset();
    ground.reset();
    target.reset();
  }

  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
};

Renderer::Renderer(const RenderSpec& spec, const CameraSpec& camera)
    : impl_(std::make_unique<Impl>(spec, camera)) {}

Renderer::~Renderer() = default;

void Renderer::render(const Frame& frame) {
  Impl& m = *impl_;
  m.context->makeCurrent();
  m.target->bindForDrawing();
  // Alpha stays 1 everywhere: the clear writes it, the passes never do (alpha-to-coverage
  // would otherwise leave partial alpha on antialiased sphere edges).
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glDepthMask(GL_TRUE);
  glClearColor(m.spec.background[0], m.spec.background[1], m.spec.background[2], 1.0f);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  checkGLError("clearing the frame");
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_FALSE);
  m.ground->draw(m.camera, m.spec);
  m.spheres->draw(frame, m.camera, m.spec);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glFinish();
  checkGLError("finishing the frame");
}

void Renderer::readback(Image& out) {
  impl_->context->makeCurrent();
  impl_->target->readback(out);
}

std::string Renderer::description() const { return impl_->context->description(); }

}  // namespace partsim
