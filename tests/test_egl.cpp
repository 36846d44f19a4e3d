// test_egl.cpp — the EGL context backend (--gl egl*) against the OSMesa one. On llvmpipe both
// run the same Mesa rasterizer, and the renderer draws only into its own FBOs, so every frame
// must be byte-identical: shipped scenes (MSAA, contact shadows, cloth meshes, sphere
// colliders, opaque and translucent box colliders, trails; and without MSAA) through the Renderer
// API, and through the CLI (PNG files). Two contexts of different backends current in turn on one
// thread keep their own state. That the EGL backend was really used is checked independently of
// partsim, by asking libEGL for its current context, and in the run summary. Also: a bad --gl value
// is a usage error (exit 2); an EGL without any vendor library fails with exit 1 and a message that
// names --gl osmesa. LIBGL_ALWAYS_SOFTWARE=1 keeps Mesa's EGL on llvmpipe where the machine has a
// GPU render node.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "core/error.h"
#include "render/gl_api.h"
#include "render/gl_context.h"
#include "render/renderer.h"
#include "scene/overrides.h"
#include "scene/world_builder.h"
#include "test_helpers.h"

using namespace partsim;
using namespace testutil;
namespace fs = std::filesystem;

namespace {

const bool kSoftware = [] {
  setenv("LIBGL_ALWAYS_SOFTWARE", "1", 1);  // before the first EGL display is made
  return true;
}();

// libEGL's own view of this thread's context (not partsim's): non-null only while an EGL
// context is current here.
void* eglCurrentContext() {
  static void* lib = dlopen("libEGL.so.1", RTLD_NOW | RTLD_LOCAL);
  if (!lib) return nullptr;
  using Fn = void* (*)();
  static const auto fn = reinterpret_cast<Fn>(dlsym(lib, "eglGetCurrentContext"));
  return fn ? fn() : nullptr;
}

std::string rendererString() { return reinterpret_cast<const char*>(glGetString(GL_RENDERER)); }

// The shared library that this thread's glClear comes from: Mesa's libglapi (through
// OSMesaGetProcAddress) for OSMesa, glvnd's libGLdispatch for EGL on Debian.
std::string libraryOfGlClear() {
  Dl_info info{};
  if (!gl::current || !dladdr(reinterpret_cast<void*>(gl::current->Clear), &info)) return "?";
  return info.dli_fname ? info.dli_fname : "?";
}

TEST(EGLContext, IsCurrentInEGLAndReportsItsPlatform) {
  ASSERT_TRUE(kSoftware);
  auto ctx = createGLContext(GLBackend::EGLSurfaceless);
  EXPECT_NE(eglCurrentContext(), nullptr);
  EXPECT_EQ(ctx->platform(), "egl surfaceless");
  EXPECT_EQ(ctx->requested(), GLBackend::EGLSurfaceless);
  EXPECT_EQ(ctx->description().rfind("EGL 1.", 0), 0u) << ctx->description();
  EXPECT_NE(ctx->description().find("surfaceless"), std::string::npos) << ctx->description();
  EXPECT_EQ(rendererString(), ctx->glRenderer());  // the table reaches this context
  GLint major = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  EXPECT_GE(major, 3);
  ctx->release();
  EXPECT_EQ(eglCurrentContext(), nullptr);
}

TEST(EGLContext, OSMesaIsNotAnEGLContext) {
  std::string osmesaLibrary;
  std::thread fresh([&] {  // a thread on which no EGL context was ever current
    auto ctx = createGLContext(GLBackend::OSMesa);
    EXPECT_EQ(eglCurrentContext(), nullptr);
    EXPECT_EQ(ctx->platform(), "osmesa");
    EXPECT_EQ(rendererString(), ctx->glRenderer());
    osmesaLibrary = libraryOfGlClear();
  });
  fresh.join();
  auto egl = createGLContext(GLBackend::EGLSurfaceless);
  EXPECT_NE(libraryOfGlClear(), osmesaLibrary) << "both backends' gl* reach the same library";
  EXPECT_NE(libraryOfGlClear(), "?");
}

// Both backends current in turn on one thread: each call reaches the context made current
// last (the two share Mesa's libglapi, so a stale dispatch would be easy to get).
TEST(EGLContext, BackendsInTurnKeepTheirOwnState) {
  auto osmesa = createGLContext(GLBackend::OSMesa);
  auto egl = createGLContext(GLBackend::EGLSurfaceless);
  const auto clearRed = [] {
    GLfloat c[4] = {};
    glGetFloatv(GL_COLOR_CLEAR_VALUE, c);
    return c[0];
  };
  for (int round = 0; round < 3; ++round) {
    osmesa->makeCurrent();
    if (round == 0) glClearColor(0.25f, 0, 0, 1);
    EXPECT_EQ(clearRed(), 0.25f) << "round " << round;
    egl->makeCurrent();
    if (round == 0) glClearColor(0.75f, 0, 0, 1);
    EXPECT_EQ(clearRed(), 0.75f) << "round " << round;
  }
}

TEST(EGLContext, DevicePlatformWorks) {
  // Mesa lists its software device where there is no GPU; egl-device takes a GPU first.
  auto ctx = createGLContext(GLBackend::EGLDevice);
  EXPECT_NE(eglCurrentContext(), nullptr);
  EXPECT_EQ(ctx->platform(), "egl device");
  EXPECT_NE(ctx->description().find(" device "), std::string::npos) << ctx->description();
}

TEST(EGLContext, MovesBetweenThreadsOnlyWhenReleased) {
  auto ctx = createGLContext(GLBackend::EGLSurfaceless);
  const std::string here = rendererString();
  std::string there, refused;
  std::thread busy([&] {  // still current on the main thread: EGL refuses
    try {
      ctx->makeCurrent();
    } catch (const RunError& e) {
      refused = e.what();
    }
  });
  busy.join();
  EXPECT_NE(refused.find("EGL_BAD_ACCESS"), std::string::npos) << refused;
  ctx->release();
  std::thread worker([&] {
    ctx->makeCurrent();
    there = rendererString();
    ctx->release();
  });
  worker.join();
  EXPECT_EQ(there, here);
  ctx->makeCurrent();
  EXPECT_EQ(rendererString(), here);
}

// Every frame of `seconds` of the scene, drawn by an OSMesa renderer, then (that one gone, so
// no GL state can be shared) by an EGL one; the passes in `mustRun` must have drawn (the
// comparison covers them), those in `mustNotRun` not.
void expectSamePixels(const std::string& name, double seconds, int msaa,
                      const std::vector<std::string>& mustRun,
                      const std::vector<std::string>& mustNotRun = {}) {
  Overrides o;
  o.width = 256;
  o.height = 192;
  o.fps = 10;
  o.duration = seconds;
  SceneSpec spec = loadScene(scenePath(name), o);
  if (msaa > 0) spec.render.msaa = msaa;
  std::vector<Frame> frames;
  auto lanes = buildLanes(spec);
  Frame scratch;
  for (int k = 0; k < spec.frameCount(); ++k) {
    for (auto& w : lanes) w->advanceTo(static_cast<double>(k) / spec.fps);
    fillLanesFrame(spec, lanes, frames.emplace_back(), scratch);
    frames.back().index = k;
  }

  std::vector<Image> expected(frames.size());
  std::string osmesaRenderer;
  {
    Renderer viaOSMesa(spec.render, spec.camera);
    ASSERT_NE(viaOSMesa.description().find("OSMesa"), std::string::npos);
    osmesaRenderer = viaOSMesa.description().substr(viaOSMesa.description().find(", ") + 2);
    for (std::size_t k = 0; k < frames.size(); ++k) {
      viaOSMesa.render(frames[k]);
      viaOSMesa.readback(expected[k]);
    }
  }
  RenderSpec eglSpec = spec.render;
  eglSpec.gl = GLBackend::EGLSurfaceless;
  Renderer viaEGL(eglSpec, spec.camera);
  ASSERT_NE(viaEGL.description().find("EGL"), std::string::npos);
  // Same rasterizer, or the comparison means nothing: "llvmpipe (LLVM 15.0.6, 256 bits), GL ..".
  ASSERT_EQ(viaEGL.description().substr(viaEGL.description().find(", ") + 2), osmesaRenderer);
  std::size_t drawn = 0;
  Image got;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    viaEGL.render(frames[k]);
    EXPECT_NE(eglCurrentContext(), nullptr);
    viaEGL.readback(got);
    const Image& want = expected[k];
    ASSERT_EQ(got.rgba.size(), want.rgba.size());
    EXPECT_TRUE(got.rgba == want.rgba) << name << " frame " << k << " differs";
    for (std::size_t i = 0; i < want.rgba.size(); i += 4)
      drawn += want.rgba[i] != want.rgba[0] || want.rgba[i + 1] != want.rgba[1];
  }
  EXPECT_GT(drawn, 1000u) << "the frames are (nearly) empty: the comparison proves nothing";
  for (const PassStats& p : viaEGL.passStats()) {
    if (std::find(mustRun.begin(), mustRun.end(), p.name) != mustRun.end()) {
      EXPECT_GT(p.frames, 0) << name << ": " << p.name << " never ran";
    }
    if (std::find(mustNotRun.begin(), mustNotRun.end(), p.name) != mustNotRun.end()) {
      EXPECT_EQ(p.frames, 0) << name << ": " << p.name << " ran";
    }
  }
}

TEST(EGLPixels, ClothMeshesSphereShadowsMsaa) {
  expectSamePixels("cloth", 0.3, -1, {"ground", "shadows", "meshes", "spheres"});
}
TEST(EGLPixels, SpringsTrails) {
  expectSamePixels("springs", 1.0, -1, {"shadows", "particles", "trails"});
}
TEST(EGLPixels, FountainParticlesShadows) {
  expectSamePixels("fountain", 1.0, -1, {"ground", "shadows", "particles"});
}
TEST(EGLPixels, BounceTranslucentBox) {
  expectSamePixels("bounce", 0.5, -1, {"ground", "shadows", "particles", "translucent"},
                   {"surfaces"});
}
TEST(EGLPixels, StairsOpaqueBoxesAndTheirShadows) {
  expectSamePixels("stairs", 1.0, -1, {"ground", "shadows", "surfaces", "particles"},
                   {"translucent"});
}
TEST(EGLPixels, FlowfieldTrailsNoShadowsNoMsaa) {
  expectSamePixels("flowfield", 1.0, 1, {"particles", "trails"}, {"shadows"});
}

// The CLI, as a user runs it: `--gl egl` against the default, PNG file bytes.
TEST(EGLCli, SameFramesAsTheDefaultAndSaysSo) {
  const fs::path dir = freshDir("egl_cli");
  const std::string args = "render " + scenePath("orbit-compare") +
                           " --size 256x192 --fps 10 --duration 1 --no-video -q -o ";
  const CliResult os = run(args + (dir / "osmesa").string());
  const CliResult egl = run(args + (dir / "egl").string() + " --gl egl", "LIBGL_ALWAYS_SOFTWARE=1");
  ASSERT_EQ(os.status, 0) << os.out;
  ASSERT_EQ(egl.status, 0) << egl.out;
  EXPECT_NE(os.out.find("OSMesa"), std::string::npos) << os.out;
  // No GPU here (else --gl egl takes it): the summary names EGL's surfaceless platform.
  EXPECT_NE(egl.out.find("  render "), std::string::npos) << egl.out;
  EXPECT_NE(egl.out.find("EGL 1."), std::string::npos) << egl.out;
  EXPECT_NE(egl.out.find("llvmpipe"), std::string::npos) << egl.out;
  EXPECT_EQ(egl.out.find("OSMesa"), std::string::npos) << egl.out;
  const std::set<std::string> files = listDir(dir / "osmesa");
  ASSERT_EQ(files.size(), 11u);
  EXPECT_EQ(listDir(dir / "egl"), files);
  for (const std::string& f : files)
    EXPECT_EQ(readFile(dir / "egl" / f), readFile(dir / "osmesa" / f)) << f;
}

TEST(EGLCli, UnknownBackendIsAUsageError) {
  for (const char* cmd : {"render ", "gallery -o /nonexistent/x "}) {
    const CliResult r = run(std::string(cmd) + scenePath("bounce") + " --gl vulkan");
    EXPECT_EQ(r.status, 2) << r.out;
    EXPECT_NE(r.out.find("--gl"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("osmesa | egl"), std::string::npos) << r.out;
  }
}

TEST(EGLCli, NoEGLVendorIsAFailedRunThatSuggestsOSMesa) {
  const fs::path dir = freshDir("egl_none");
  const CliResult r = run("render " + scenePath("bounce") + " --size 64x48 --duration 0.1 " +
                              "--no-video -q --gl egl -o " + (dir / "out").string(),
                          "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("--gl egl"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--gl osmesa"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("surfaceless"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "out" / "frame_00000.png"));
}

TEST(GLBackendNames, RoundTrip) {
  for (std::string_view n : glBackendNames()) {
    const auto b = parseGLBackend(n);
    ASSERT_TRUE(b.has_value()) << n;
    EXPECT_EQ(glBackendName(*b), n);
  }
  EXPECT_FALSE(parseGLBackend("OSMesa").has_value());  // names are exact, lower case
  EXPECT_FALSE(parseGLBackend("").has_value());
}

}  // namespace
