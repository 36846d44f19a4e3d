// test_golden.cpp — image-diff regression tests: frame 45 (t = 1.5 s after any preroll) of every
// shipped scene, rendered at 256×192 by the CLI, against a golden PNG in tests/golden/, compared
// with the code of `partsim diff`. The tolerance (a channel may differ by 8/255; at most 2 pixels
// may exceed that) absorbs llvmpipe rounding — which in practice is none: renders are
// pixel-identical across processes and thread counts, tested below — and is proven tight by
// mutation: moving one particle by ~3 pixels, changing the colours or dropping a pass fails it.
//
// Scenes with a keyframed camera ([[camera.key]]) whose frame 45 lies between two keys are
// the golden of the interpolated camera: moving a key, or replacing the curve between the keys
// by a straight line or by the previous key's still camera, fails them (GoldenCamera below).
//
// Re-bless after an intended change:  PARTSIM_BLESS=1 ctest --test-dir build -R Golden
// On failure the actual and diff images are written next to the test's scratch folder and
// the message names them.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <optional>
#include <vector>

#include "io/image_diff.h"
#include "io/png.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "scene/overrides.h"
#include "scene/world_builder.h"
#include "test_helpers.h"

using namespace partsim;
using namespace testutil;
namespace fs = std::filesystem;

namespace {

constexpr int kFrame = 45;  // 1.5 s at 30 fps (after a [scene] preroll: SceneSpec::frameTime)
constexpr int kThreshold = 8;
constexpr std::size_t kMaxDiffering = 2;

const fs::path kGoldenDir = fs::path(PARTSIM_SOURCE_DIR) / "tests" / "golden";

std::vector<std::string> sceneNames() {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(fs::path(PARTSIM_SOURCE_DIR) / "scenes"))
    if (e.path().extension() == ".toml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

SceneSpec smallSpec(const std::string& name) {
  Overrides o;
  o.width = 256;
  o.height = 192;
  o.duration = kFrame / 30.0;
  return loadScene(scenePath(name), o);
}

// Renders frame kFrame of a scene with the CLI, as a user would, without the text overlay
// (lane labels, colour bars, titles): these goldens are the renderer's picture, which the
// in-process renders below reproduce; the overlay has its own goldens (test_overlay.cpp).
Image renderWithCli(const std::string& name, const fs::path& dir, const std::string& env = "") {
  const CliResult r = run("render " + scenePath(name) + " --size 256x192 --duration 1.5 " +
                              "--no-video --no-overlay -q -o " + dir.string(),
                          env);
  EXPECT_EQ(r.status, 0) << r.out;
  return readPng((dir / "frame_00045.png").string());
}

// The same frame rendered in this process, with a hook to mutate it before drawing, and the
// camera the pipeline gives it (a moving one at the frame's time) unless `still` replaces it.
Image renderInProcess(const SceneSpec& spec, const std::function<void(Frame&)>& mutate = {},
                      const std::optional<CameraSpec>& still = std::nullopt) {
  auto lanes = buildLanes(spec);
  Frame frame, scratch;
  // Every frame, as the pipeline does (trail history), from the first of a [scene] preroll.
  for (int k = -spec.prerollFrames(); k <= kFrame; ++k) {
    for (auto& w : lanes) w->advanceTo(spec.frameTime(k));
    fillLanesFrame(spec, lanes, frame, scratch);
  }
  if (mutate) mutate(frame);
  Renderer renderer(spec.render, spec.camera);
  if (still)
    renderer.setCamera(*still);
  else if (spec.camera.moves())
    renderer.setCamera(cameraFor(spec.camera, frame));
  renderer.render(frame);
  Image img;
  renderer.readback(img);
  return img;
}

bool withinTolerance(const Image& a, const Image& b) {
  return compareImages(a, b, kThreshold).differing <= kMaxDiffering;
}

// Moves the most visible particle (largest on screen) by about 3 pixels sideways; a scene
// that draws no particles (a cloth) gets its mesh vertex nearest the camera moved instead.
void moveOneParticle(Frame& f, const CameraSpec& cam, int height) {
  const double tanHalf = std::tan(cam.fovDeg * M_PI / 360.0);
  auto dist = [&](const float* p) {
    double d = 0;
    for (int k = 0; k < 3; ++k) d += std::pow(p[k] - cam.eye[k], 2);
    return std::sqrt(d);
  };
  float* target = nullptr;
  double best = -1;
  for (std::size_t i = 0; i < f.particleCount(); ++i) {
    const double size = f.radii[i] / dist(&f.positions[3 * i]);
    if (size > best) best = size, target = &f.positions[3 * i];
  }
  if (!target)
    for (auto& m : f.meshes)
      for (std::size_t v = 0; v < m.positions.size(); v += 3) {
        const double near = 1.0 / dist(&m.positions[v]);
        if (near > best) best = near, target = &m.positions[v];
      }
  ASSERT_NE(target, nullptr);
  const double pixel = 2.0 * dist(target) * tanHalf / height;  // metres per pixel there
  target[0] += static_cast<float>(3.0 * pixel);
}

// gtest names: letters, digits and '_' only.
std::string testName(const ::testing::TestParamInfo<std::string>& p) {
  std::string n = p.param;
  std::replace(n.begin(), n.end(), '-', '_');
  return n;
}

}  // namespace

class Golden : public ::testing::TestWithParam<std::string> {};

TEST_P(Golden, FrameMatchesTheGoldenImage) {
  const std::string name = GetParam();
  const fs::path dir = freshDir("golden_" + name);
  const Image actual = renderWithCli(name, dir / "frames");
  ASSERT_EQ(actual.width, 256);
  const fs::path golden = kGoldenDir / (name + ".png");
  if (std::getenv("PARTSIM_BLESS")) {
    writePng(golden.string(), actual);
    GTEST_SKIP() << "blessed " << golden;
  }
  ASSERT_TRUE(fs::exists(golden)) << golden << " is missing: run PARTSIM_BLESS=1 ctest -R Golden";
  const Image want = readPng(golden.string());
  const DiffMetrics m = compareImages(want, actual, kThreshold);
  if (m.differing > kMaxDiffering) {
    const fs::path a = dir / (name + "_actual.png"), d = dir / (name + "_diff.png");
    writePng(a.string(), actual);
    writePng(d.string(), diffImage(want, actual, kThreshold));
    FAIL() << name << ": frame " << kFrame << " differs from " << golden << ": " << formatMetrics(m)
           << "\n  actual: " << a << "\n  diff:   " << d;
  }
}

INSTANTIATE_TEST_SUITE_P(Scenes, Golden, ::testing::ValuesIn(sceneNames()), testName);

class GoldenMutation : public ::testing::TestWithParam<std::string> {};

// The tolerance is tight: each mutation of the golden frame must fail the comparison, while
// the unmutated in-process render passes it (it is the same picture as the CLI's).
TEST_P(GoldenMutation, ToleranceCatchesAMovedParticleAChangedColourAndAMissingPass) {
  const std::string name = GetParam();
  const fs::path golden = kGoldenDir / (name + ".png");
  if (!fs::exists(golden)) GTEST_SKIP() << "no golden yet";
  const Image want = readPng(golden.string());
  const SceneSpec spec = smallSpec(name);
  ASSERT_TRUE(withinTolerance(want, renderInProcess(spec))) << "in-process render differs";

  // One particle moved by about 3 pixels (sideways on screen, at its depth).
  const Image moved =
      renderInProcess(spec, [&](Frame& f) { moveOneParticle(f, cameraFor(spec.camera, f), 192); });
  EXPECT_FALSE(withinTolerance(want, moved)) << name << ": a particle moved 3 px went unnoticed";

  // A changed colour: every particle and mesh a little redder (+0.1).
  const Image recoloured = renderInProcess(spec, [](Frame& f) {
    for (std::size_t i = 0; i < f.colors.size(); i += 3)
      f.colors[i] = std::min(1.0f, f.colors[i] + 0.1f);
    for (auto& m : f.meshes) m.frontColor[0] = std::min(1.0f, m.frontColor[0] + 0.1f);
  });
  EXPECT_FALSE(withinTolerance(want, recoloured)) << name << ": a colour change went unnoticed";

  // A missing pass: the scene's most specific layer (mesh, trails, collider spheres, boxes),
  // or the shadows, or the ground.
  SceneSpec noShadows = spec;
  noShadows.render.shadows = false;
  const Image missing = renderInProcess(noShadows, [](Frame& f) {
    if (!f.meshes.empty())
      f.meshes.clear();
    else if (!f.trails.empty())
      f.trails.clear();
    else if (!f.spheres.empty())
      f.spheres.clear();
    else if (!f.boxes.empty())
      f.boxes.clear();
  });
  EXPECT_FALSE(withinTolerance(want, missing)) << name << ": a missing pass went unnoticed";
}

INSTANTIATE_TEST_SUITE_P(Scenes, GoldenMutation, ::testing::ValuesIn(sceneNames()), testName);

TEST(Determinism, SameFrameIsPixelIdenticalAcrossProcessesAndRendererThreadCounts) {
  const fs::path dir = freshDir("golden_determinism");
  const Image a = renderWithCli("fountain", dir / "a", "");
  const Image b = renderWithCli("fountain", dir / "b", "");
  const Image one = renderWithCli("fountain", dir / "one", "LP_NUM_THREADS=1");
  const Image two = renderWithCli("fountain", dir / "two", "LP_NUM_THREADS=2");
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a.rgba, b.rgba) << "two processes";
  EXPECT_EQ(one.rgba, two.rgba) << "1 vs 2 renderer threads";
  EXPECT_EQ(a.rgba, one.rgba);
}

// The pipeline's overlap (frame k rasterised while frame k-1 goes to the sinks) and the
// read-back's row order by GL_MESA_pack_invert change no pixel: every frame equals the serial
// order's and the flip-copy's.
TEST(Determinism, OverlappedPipelineAndPackInvertGiveTheSameFrames) {
  const fs::path dir = freshDir("golden_overlap");
  auto frames = [&](const std::string& sub, const std::string& env) {
    const CliResult r = run("render " + scenePath("fountain") + " --size 256x192 --duration 0.5 " +
                                "--no-video -q -o " + (dir / sub).string(),
                            env);
    EXPECT_EQ(r.status, 0) << r.out;
    std::vector<Image> out;
    for (int k = 0; k <= 15; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%05d.png", k);
      out.push_back(readPng((dir / sub / name).string()));
    }
    return out;
  };
  const std::vector<Image> overlapped = frames("overlapped", "");
  const std::vector<Image> serial = frames("serial", "PARTSIM_RENDER_OVERLAP=0");
  const std::vector<Image> flipped = frames("flipped", "PARTSIM_GL_PACK_INVERT=0");
  for (std::size_t k = 0; k < overlapped.size(); ++k) {
    ASSERT_FALSE(overlapped[k].empty());
    EXPECT_EQ(overlapped[k].rgba, serial[k].rgba) << "frame " << k << ": overlapped vs serial";
    EXPECT_EQ(overlapped[k].rgba, flipped[k].rgba) << "frame " << k << ": pack_invert vs flip";
  }
}

// The simulation on its own thread (app/pipeline.cpp SimulationThread), one frame ahead of the
// renderer, changes no byte: every PNG, the MP4 and the trace equal those of the serial loop
// (PARTSIM_SIM_THREAD=0 PARTSIM_RENDER_OVERLAP=0), on 1 and 3 simulation threads, and with
// motion blur (its sub-frames are simulated on that thread too). The fountain has a preroll.
namespace {

// The fountain with motion_blur = 3, written to dir/blurred.toml; returns its path.
std::string blurredFountain(const fs::path& dir) {
  std::string blurred = readFile(scenePath("fountain"));
  const std::size_t at = blurred.find("[render]\n");
  EXPECT_NE(at, std::string::npos);
  if (at != std::string::npos) blurred.insert(at + 9, "motion_blur = 3\n");
  return writeFile(dir / "blurred.toml", blurred);
}

}  // namespace

TEST(Determinism, SimulationThreadGivesTheSameFramesVideoAndTraceAsTheSerialLoop) {
  const fs::path dir = freshDir("golden_sim_thread");
  const std::string blurScene = blurredFountain(dir);
  constexpr int kFrames = 10;  // --duration 0.3 at 30 fps
  auto outputs = [&](const std::string& scene, const std::string& sub, const std::string& env) {
    const fs::path out = dir / sub;
    const CliResult r = run("render " + scene + " --size 192x108 --duration 0.3 -q -o " +
                                out.string() + " --trace " + (dir / (sub + ".csv")).string(),
                            env);
    EXPECT_EQ(r.status, 0) << sub << "\n" << r.out;
    std::vector<std::string> files;
    for (int k = 0; k < kFrames; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%05d.png", k);
      files.push_back(readFile(out / name));
    }
    EXPECT_FALSE(fs::exists(out / "frame_00010.png")) << sub;
    files.push_back(readFile(out / "fountain.mp4"));
    files.push_back(readFile(dir / (sub + ".csv")));
    return files;
  };
  const std::string serialEnv = "PARTSIM_SIM_THREAD=0 PARTSIM_RENDER_OVERLAP=0";
  for (const std::string& scene : {scenePath("fountain"), blurScene}) {
    const std::vector<std::string> serial =
        outputs(scene, "serial", serialEnv + " PARTSIM_THREADS=1");
    const std::vector<std::string> one = outputs(scene, "one", "PARTSIM_THREADS=1");
    const std::vector<std::string> three = outputs(scene, "three", "PARTSIM_THREADS=3");
    ASSERT_EQ(serial.size(), kFrames + 2u);
    for (std::size_t k = 0; k < serial.size(); ++k) {
      const std::string what = k < kFrames    ? "frame " + std::to_string(k)
                               : k == kFrames ? "mp4"
                                              : "trace";
      ASSERT_GT(serial[k].size(), 100u) << scene << " " << what;
      EXPECT_TRUE(one[k] == serial[k]) << scene << " " << what << ": 1 thread vs serial";
      EXPECT_TRUE(three[k] == serial[k]) << scene << " " << what << ": 3 threads vs serial";
    }
  }
}

// With the video as the only sink (--no-png) the pipeline hands it each image by move and reads
// the next frame back into the one the encoder is done with (VideoSink::push(Image&&),
// takeSpare); with PNGs too the video gets copies. The MP4's bytes are the same either way, with
// and without motion blur (whose frames are averaged into the image).
TEST(Determinism, TheVideoAloneTakesTheFramesAndWritesTheBytesOfCopies) {
  const fs::path dir = freshDir("golden_moved_frames");
  for (const std::string& scene : {scenePath("fountain"), blurredFountain(dir)}) {
    auto mp4 = [&](const std::string& sub, const std::string& flags) {
      const fs::path out = dir / sub;
      const CliResult r = run("render " + scene + " --size 192x108 --duration 0.5 -q " + flags +
                              " -o " + out.string());
      EXPECT_EQ(r.status, 0) << sub << "\n" << r.out;
      return readFile(out / "fountain.mp4");
    };
    const std::string copied = mp4("copied", "");
    const std::string moved = mp4("moved", "--no-png");
    ASSERT_GT(copied.size(), 1000u) << scene;
    EXPECT_TRUE(moved == copied) << scene << ": --no-png's MP4 differs from the one beside PNGs";
  }
}

// ---- a keyframed camera ----------------------------------------------------------------------

namespace {

// The keys i and i + 1 of a scene's camera that frame kFrame lies strictly between, if any.
std::optional<std::size_t> keyBefore(const SceneSpec& spec) {
  const double t = spec.frameTime(kFrame);
  const auto& keys = spec.camera.keys;
  for (std::size_t i = 0; i + 1 < keys.size(); ++i)
    if (keys[i].t < t && t < keys[i + 1].t) return i;
  return std::nullopt;
}

std::vector<std::string> keyframedScenes() {
  std::vector<std::string> names;
  for (const std::string& n : sceneNames())
    if (keyBefore(smallSpec(n))) names.push_back(n);
  return names;
}

// Keys i and i + 1 joined by a straight line at constant speed (what the Hermite curve is not).
CameraSpec linearBetweenKeys(const SceneSpec& spec, std::size_t i) {
  const CameraKey &a = spec.camera.keys[i], &b = spec.camera.keys[i + 1];
  const float s = static_cast<float>((spec.frameTime(kFrame) - a.t) / (b.t - a.t));
  CameraSpec c = spec.camera;
  c.keys.clear();
  for (int k = 0; k < 3; ++k) {
    c.eye[k] = a.eye[k] + s * (b.eye[k] - a.eye[k]);
    c.target[k] = a.target[k] + s * (b.target[k] - a.target[k]);
  }
  c.fovDeg = a.fovDeg + s * (b.fovDeg - a.fovDeg);
  return c;
}

}  // namespace

// At least one shipped scene keeps a golden of the interpolated camera.
TEST(GoldenCamera, AShippedSceneHasItsGoldenFrameBetweenTwoCameraKeys) {
  EXPECT_FALSE(keyframedScenes().empty());
}

class GoldenCamera : public ::testing::TestWithParam<std::string> {};

// The golden frame is the camera on its curve between two keys: moving the key that weighs
// most there by 10 cm sideways (eye and target), stopping at the previous key, or a straight
// line between the keys each fails it. (At s = 1/2 between two end keys the eased curve is the
// line's midpoint, so the line is only tried where the two differ by more than 2 cm.)
TEST_P(GoldenCamera, AMovedKeyOrAnotherPathBetweenTheKeysFailsTheGolden) {
  const std::string name = GetParam();
  const fs::path golden = kGoldenDir / (name + ".png");
  if (!fs::exists(golden)) GTEST_SKIP() << "no golden yet";
  const Image want = readPng(golden.string());
  const SceneSpec spec = smallSpec(name);
  const std::size_t i = *keyBefore(spec);
  ASSERT_TRUE(withinTolerance(want, renderInProcess(spec))) << "in-process render differs";

  const double t = spec.frameTime(kFrame);
  const auto& keys = spec.camera.keys;
  const std::size_t heavier = t - keys[i].t < keys[i + 1].t - t ? i : i + 1;
  SceneSpec moved = spec;
  moved.camera.keys[heavier].eye[0] += 0.1f;
  moved.camera.keys[heavier].target[0] += 0.1f;
  EXPECT_FALSE(withinTolerance(want, renderInProcess(moved)))
      << name << ": key " << heavier << " moved by 10 cm went unnoticed";

  CameraSpec previous = spec.camera;
  previous.keys.clear();
  previous.eye = keys[i].eye, previous.target = keys[i].target, previous.fovDeg = keys[i].fovDeg;
  EXPECT_FALSE(withinTolerance(want, renderInProcess(spec, {}, previous)))
      << name << ": the camera held at key " << i << " went unnoticed";

  const CameraSpec line = linearBetweenKeys(spec, i), curve = cameraAt(spec.camera, t);
  double apart = 0.0;
  for (int k = 0; k < 3; ++k)
    apart = std::max(apart, std::abs(static_cast<double>(line.eye[k] - curve.eye[k])));
  if (apart > 0.02) {
    EXPECT_FALSE(withinTolerance(want, renderInProcess(spec, {}, line)))
        << name << ": a straight path between the keys (" << apart << " m off) went unnoticed";
  }
}

INSTANTIATE_TEST_SUITE_P(Scenes, GoldenCamera, ::testing::ValuesIn(keyframedScenes()), testName);
