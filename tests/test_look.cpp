// test_look.cpp — the depth cues and the look of particles (issue 15): drop shadows under
// particles high above the ground, drop lines from them to the ground, and the minimum splat
// (no particle drawn smaller than a pixel). Each cue is proven to be in the picture by
// rendering with and without it; a golden image fixes the depth cues' look.
//
// Re-bless the golden after an intended change:  PARTSIM_BLESS=1 build/tests/test_look
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include "core/error.h"
#include "io/image_diff.h"
#include "io/png.h"
#include "render/drop_lines.h"
#include "render/image_average.h"
#include "render/sphere_pass.h"
#include "render_test_helpers.h"
#include "scene/scene_spec.h"
#include "test_helpers.h"

namespace partsim {
namespace {

namespace fs = std::filesystem;

constexpr int kW = 160, kH = 120;

int brightness(const std::uint8_t* p) { return p[0] + p[1] + p[2]; }

// A pixel of a that differs from b by more than `threshold` in some channel.
bool differs(const Image& a, const Image& b, int x, int y, int threshold = 8) {
  const std::uint8_t* p = a.pixel(x, y);
  const std::uint8_t* q = b.pixel(x, y);
  for (int c = 0; c < 3; ++c)
    if (std::abs(p[c] - q[c]) > threshold) return true;
  return false;
}

int countDiffering(const Image& a, const Image& b, int threshold = 8) {
  int n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) n += differs(a, b, x, y, threshold);
  return n;
}

// Distance from p to the segment ab (pixels).
float toSegment(glm::vec2 p, glm::vec2 a, glm::vec2 b) {
  const glm::vec2 ab = b - a;
  const float t = std::clamp(glm::dot(p - a, ab) / glm::dot(ab, ab), 0.0f, 1.0f);
  return glm::length(p - (a + t * ab));
}

glm::vec2 centreOf(int x, int y) { return {float(x) + 0.5f, float(y) + 0.5f}; }

// ---- drop shadows -------------------------------------------------------------------------

// A ball of bounce's size (6 cm) at bounce's cloud height (1.2 m): its contact shadow has long
// faded (10 radii), the drop shadow darkens the ground straight below it.
TEST(DropShadows, AHighParticleDarkensTheGroundStraightBelowIt) {
  const CameraSpec cam = camera({0.0f, 2.1f, 3.3f}, {0.0f, 0.35f, 0.0f});
  RenderSpec on = smallSpec(kW, kH), off = smallSpec(kW, kH);
  off.dropShadows = false;
  RenderSpec none = smallSpec(kW, kH);
  none.shadows = false;
  Frame f;
  const glm::vec3 ball{0.3f, 1.2f, 0.2f};
  addParticle(f, ball, kRed, 0.06f);
  const Image withDrop = renderOnce(on, cam, f), contactOnly = renderOnce(off, cam, f);
  const Image noShadows = renderOnce(none, cam, f);
  EXPECT_EQ(contactOnly.rgba, noShadows.rgba) << "too high for a contact shadow";

  // Where the drop shadow darkened the ground: centred on the point below the ball.
  const glm::vec2 below = projectToImage(cam, kW, kH, {ball.x, 0.0f, ball.z});
  const glm::vec2 ballAt = projectToImage(cam, kW, kH, ball);
  long long darkening = 0;
  glm::vec2 weighted{0.0f};
  int brighter = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const int d = brightness(contactOnly.pixel(x, y)) - brightness(withDrop.pixel(x, y));
      brighter += d < 0;
      if (d <= 0) continue;
      darkening += d;
      weighted += float(d) * centreOf(x, y);
    }
  ASSERT_GT(darkening, 200);
  EXPECT_EQ(brighter, 0);
  const glm::vec2 centroid = weighted / float(darkening);
  EXPECT_LT(glm::length(centroid - below), 1.5f) << "the shadow is straight below the ball";
  EXPECT_GT(glm::length(below - ballAt), 20.0f) << "(the test's ball is well above its shadow)";
}

TEST(DropShadows, NearTheGroundTheContactShadowIsUnchanged) {
  const CameraSpec cam = camera({0.0f, 3.0f, 2.5f}, {0.0f, 0.0f, 0.0f});
  RenderSpec on = smallSpec(kW, kH), off = smallSpec(kW, kH);
  off.dropShadows = false;
  for (const float gap : {0.0f, 0.1f, 0.2f}) {  // up to 1.33 of the 10 radii of fade
    Frame f;
    addParticle(f, {0.0f, 0.15f + gap, 0.0f}, kRed, 0.15f);
    EXPECT_EQ(renderOnce(on, cam, f).rgba, renderOnce(off, cam, f).rgba) << "gap " << gap;
  }
}

// ---- drop lines ---------------------------------------------------------------------------

struct LineScene {
  CameraSpec cam = camera({0.0f, 1.2f, 3.0f}, {0.0f, 0.6f, 0.0f});
  RenderSpec on = [] {
    RenderSpec s = smallSpec(kW, kH);
    s.shadows = false;  // the line alone changes the picture
    s.dropLines = true;
    s.dropLineMinHeight = 0.25f;
    return s;
  }();
  RenderSpec off = [this] {
    RenderSpec s = on;
    s.dropLines = false;
    return s;
  }();
};

TEST(DropLines, TheLineRunsFromTheParticleDownToItsGroundPoint) {
  LineScene s;
  Frame f;
  const glm::vec3 p{0.4f, 1.0f, 0.0f};
  addParticle(f, p, kGreen, 0.04f);
  const Image with = renderOnce(s.on, s.cam, f), without = renderOnce(s.off, s.cam, f);
  const glm::vec2 top = projectToImage(s.cam, kW, kH, p);
  const glm::vec2 bottom = projectToImage(s.cam, kW, kH, {p.x, 0.0f, p.z});
  int n = 0, off = 0;
  float nearBottom = 1e9f;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      if (!differs(with, without, x, y)) continue;
      ++n;
      off += toSegment(centreOf(x, y), top, bottom) > 1.5f;
      nearBottom = std::min(nearBottom, glm::length(centreOf(x, y) - bottom));
    }
  const float length = glm::length(top - bottom);
  ASSERT_GT(length, 40.0f);
  EXPECT_EQ(off, 0) << "every pixel of the line lies on the segment centre -> ground point";
  EXPECT_GT(n, int(0.8f * length)) << "the line is continuous, " << length << " px long";
  EXPECT_LT(nearBottom, 1.5f) << "it reaches the ground";
}

TEST(DropLines, BelowTheThresholdThereIsNoLine) {
  LineScene s;
  Frame f;
  addParticle(f, {0.4f, 0.2f, 0.0f}, kGreen, 0.04f);  // 0.2 m < 0.25 m
  const Image without = renderOnce(s.off, s.cam, f);
  EXPECT_EQ(renderOnce(s.on, s.cam, f).rgba, without.rgba);
  RenderSpec lower = s.on;
  lower.dropLineMinHeight = 0.15f;  // now it is above the threshold: the line shows
  EXPECT_GT(countDiffering(renderOnce(lower, s.cam, f), without), 5);

  TrailDraw lines;
  Frame two = f;
  addParticle(two, {0.0f, 0.26f, 0.0f}, kRed, 0.01f);
  dropLines(two, s.on, lines);
  ASSERT_EQ(lines.offsets, (std::vector<std::uint32_t>{0, 2}));
  EXPECT_EQ(lines.points, (std::vector<float>{0.0f, 0.26f, 0.0f, 0.0f, 0.0f, 0.0f}));
  EXPECT_FLOAT_EQ(lines.colors[0], kDropLineShade * kRed.x);
  EXPECT_FALSE(lines.fade);
}

// ---- minimum splat ------------------------------------------------------------------------

// Metres per pixel at distance d on the view axis (vertical fov of the default camera).
float pixelMetres(const CameraSpec& cam, float d) {
  return 2.0f * d * std::tan(glm::radians(cam.fovDeg) * 0.5f) / float(kH);
}

// A particle of 1 cm whose silhouette radius is 0.2 px, centred at sub-pixel offsets across a
// pixel (its centre, edges and corner): pixels it changes, from each render.
std::vector<int> subPixelCoverage(const RenderSpec& spec) {
  const CameraSpec cam = camera({0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, -1.0f});
  const float r = 0.01f;
  const float d = r / (0.2f * pixelMetres(cam, 1.0f));  // 0.2 px of radius at distance d
  const float px = pixelMetres(cam, d);
  Image empty = renderOnce(spec, cam, Frame{});
  std::vector<int> covered;
  for (const float ox : {0.0f, 0.25f, 0.5f})
    for (const float oy : {0.0f, 0.25f, 0.5f}) {
      Frame f;  // (0, 0) is the corner of four pixels at the image centre (even sizes)
      addParticle(f, {ox * px, oy * px, -d}, {1.0f, 1.0f, 1.0f}, r);
      covered.push_back(countDiffering(renderOnce(spec, cam, f), empty, 4));
    }
  return covered;
}

// Particles against the background only, at `msaa` samples; `exact`: the true size.
RenderSpec againstTheSky(int msaa, bool exact = false) {
  RenderSpec spec = smallSpec(kW, kH);
  spec.ground = false;
  spec.msaa = msaa;
  spec.minSplat = !exact;
  return spec;
}

TEST(MinSplat, AParticleOfAFifthOfAPixelStillCoversAPixel) {
  for (const int msaa : {4, 1}) {
    const RenderSpec spec = againstTheSky(msaa);
    const std::vector<int> covered = subPixelCoverage(spec);
    for (const int n : covered) EXPECT_GE(n, 1) << "msaa " << msaa;
    // The mutation: at its true size it misses every pixel centre at some offsets.
    const std::vector<int> lost = subPixelCoverage(againstTheSky(msaa, true));
    std::printf(
        "msaa %d: of 9 sub-pixel offsets a 0.2 px particle covers no pixel at %d "
        "(true size), %d (min_splat)\n",
        msaa, int(std::count(lost.begin(), lost.end(), 0)),
        int(std::count(covered.begin(), covered.end(), 0)));
    EXPECT_EQ(*std::min_element(lost.begin(), lost.end()), 0) << "msaa " << msaa;
  }
  EXPECT_EQ(minSplatPixels(4), 0.5f);
  EXPECT_EQ(minSplatPixels(1), 0.75f);
}

// Sparkle: a far cloud drifting by a fraction of a pixel per frame. Counts the pixels that
// switch between background and particle from one frame to the next, and the spread of the
// cloud's total brightness over the frames (a steady cloud keeps it).
struct Sparkle {
  double toggledPerFrame = 0.0;
  double brightnessSpread = 0.0;  // (max - min) / mean of the summed brightness
};
Sparkle sparkle(const RenderSpec& spec) {
  const CameraSpec cam = camera({0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, -1.0f});
  const float d = 40.0f, r = 0.01f;  // about 0.04 px of radius
  const float px = pixelMetres(cam, d);
  Frame f;
  std::uint32_t seed = 12345;
  auto uniform = [&] {
    seed = seed * 1664525u + 1013904223u;
    return float(seed >> 8) / float(1u << 24);
  };
  for (int i = 0; i < 300; ++i)
    addParticle(f, {(uniform() - 0.5f) * 100.0f * px, (uniform() - 0.5f) * 80.0f * px, -d},
                {0.9f, 0.9f, 1.0f}, r);
  Renderer renderer(spec, cam);
  Image prev, img;
  Sparkle s;
  std::vector<long long> sums;
  const int bgLevel = brightness(renderOnce(spec, cam, Frame{}).pixel(0, 0));
  for (int k = 0; k < 16; ++k) {
    Frame moved = f;
    for (std::size_t i = 0; i < moved.particleCount(); ++i)
      moved.positions[3 * i] += 0.137f * float(k) * px;  // 0.137 px per frame
    renderer.render(moved);
    renderer.readback(img);
    long long sum = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) sum += std::max(brightness(img.pixel(x, y)) - bgLevel, 0);
    sums.push_back(sum);
    if (k > 0)
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
          const bool a = brightness(img.pixel(x, y)) > bgLevel + 12;
          const bool b = brightness(prev.pixel(x, y)) > bgLevel + 12;
          s.toggledPerFrame += a != b;
        }
    prev = img;
  }
  s.toggledPerFrame /= 15.0;
  const auto [lo, hi] = std::minmax_element(sums.begin(), sums.end());
  double mean = 0.0;
  for (long long v : sums) mean += double(v) / double(sums.size());
  s.brightnessSpread = mean > 0.0 ? double(*hi - *lo) / mean : 1.0;
  return s;
}

TEST(MinSplat, AFarCloudDriftingSlowlyDoesNotSparkle) {
  for (const int msaa : {4, 1}) {
    const Sparkle with = sparkle(againstTheSky(msaa)), without = sparkle(againstTheSky(msaa, true));
    std::printf(
        "msaa %d: toggled pixels per frame %.1f (min_splat) vs %.1f (true size); "
        "brightness spread %.3f vs %.3f\n",
        msaa, with.toggledPerFrame, without.toggledPerFrame, with.brightnessSpread,
        without.brightnessSpread);
    EXPECT_LT(with.brightnessSpread, 0.1) << "msaa " << msaa;
    EXPECT_LT(with.brightnessSpread, 0.5 * without.brightnessSpread) << "msaa " << msaa;
  }
}

// ---- golden -------------------------------------------------------------------------------

// `actual` against tests/golden/look/NAME.png (a channel may differ by 8/255 on at most 2
// pixels, as in test_golden.cpp); PARTSIM_BLESS=1 writes it instead.
void expectGolden(const std::string& name, const Image& actual) {
  const fs::path golden =
      fs::path(PARTSIM_SOURCE_DIR) / "tests" / "golden" / "look" / (name + ".png");
  if (std::getenv("PARTSIM_BLESS")) {
    fs::create_directories(golden.parent_path());
    writePng(golden.string(), actual);
    GTEST_SKIP() << "blessed " << golden;
  }
  ASSERT_TRUE(fs::exists(golden)) << golden << " is missing: run PARTSIM_BLESS=1 test_look";
  const DiffMetrics m = compareImages(readPng(golden.string()), actual, 8);
  if (m.differing > 2) {
    const fs::path a = testutil::freshDir("look_golden_" + name) / (name + "_actual.png");
    writePng(a.string(), actual);
    FAIL() << "differs from " << golden << ": " << formatMetrics(m) << "\n  actual: " << a;
  }
}

// Three balls over the ground at 0.1, 0.6 and 1.2 m, with drop shadows and drop lines.
Image depthCuesPicture() {
  RenderSpec spec = smallSpec(kW, kH);
  spec.width = 256;
  spec.height = 192;
  spec.dropLines = true;
  Frame f;
  addParticle(f, {-0.8f, 0.16f, 0.0f}, kRed, 0.06f);
  addParticle(f, {0.0f, 0.6f, -0.3f}, kGreen, 0.06f);
  addParticle(f, {0.7f, 1.2f, 0.2f}, kBlue, 0.06f);
  return renderOnce(spec, camera({0.0f, 1.8f, 3.2f}, {0.0f, 0.5f, 0.0f}), f);
}

// ---- motion blur --------------------------------------------------------------------------

TEST(ImageAverage, TheMeanOfCopiesIsTheImageAndOfTwoTheRoundedMidpoint) {
  Image a(2, 1), b(2, 1);
  for (std::size_t i = 0; i < a.rgba.size(); ++i) {
    a.rgba[i] = static_cast<std::uint8_t>(37 * i + 11);
    b.rgba[i] = static_cast<std::uint8_t>(a.rgba[i] + 3);  // midpoints end in .5: round up
  }
  ImageAverage avg;
  for (int k = 0; k < 7; ++k) avg.add(a);
  Image out;
  avg.result(out);
  EXPECT_EQ(out.rgba, a.rgba);
  avg.clear();
  avg.add(a);
  avg.add(b);
  avg.result(out);
  for (std::size_t i = 0; i < a.rgba.size(); ++i) EXPECT_EQ(out.rgba[i], a.rgba[i] + 2);
  EXPECT_THROW(avg.add(Image(3, 1)), RunError);
}

// One ball at 6 m/s along x, no forces (symplectic Euler keeps v exactly), seen from 4 m:
// 0.6 m, about 22 px, per frame interval at 10 fps. `blur`: the [render] motion_blur line.
std::string movingBall(const std::string& blur) {
  return "[scene]\nname = \"blur\"\nduration = 0.2\nfps = 10\n"
         "[solver]\nintegrator = \"symplectic-euler\"\ndt = 0.0125\n"
         "[camera]\neye = [0.0, 0.0, 4.0]\ntarget = [0.0, 0.0, 0.0]\nfov = 45.0\n"
         "[render]\nwidth = 160\nheight = 120\nground = false\nbackground = [0.0, 0.0, 0.0]\n" +
         blur +
         "\n[[particle]]\nposition = [-0.6, 0.0, 0.0]\nvelocity = [6.0, 0.0, 0.0]\n"
         "radius = 0.05\ncolor = [1.0, 1.0, 1.0]\n";
}

struct BlurRun {
  Image last;         // frame 2 (t = 0.2 s)
  std::string trace;  // the trace CSV
  std::vector<std::string> pngs;
};
BlurRun renderBall(const std::string& name, const std::string& blur) {
  const fs::path dir = testutil::freshDir("look_blur_" + name);
  const std::string scene = testutil::writeFile(dir / "blur.toml", movingBall(blur));
  const testutil::CliResult r =
      testutil::run("render " + scene + " --no-video -q -o " + (dir / "out").string() +
                    " --trace " + (dir / "trace.csv").string());
  EXPECT_EQ(r.status, 0) << r.out;
  BlurRun b;
  b.last = readPng((dir / "out" / "frame_00002.png").string());
  b.trace = testutil::readFile(dir / "trace.csv");
  for (int k = 0; k <= 2; ++k) {
    char n[32];
    std::snprintf(n, sizeof n, "frame_%05d.png", k);
    b.pngs.push_back(testutil::readFile(dir / "out" / n));
  }
  return b;
}

// Column sums of brightness (the ball moves along a row).
std::vector<long long> columnSums(const Image& img) {
  std::vector<long long> c(static_cast<std::size_t>(img.width), 0);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      c[static_cast<std::size_t>(x)] += brightness(img.pixel(x, y));
  return c;
}

TEST(MotionBlur, AMovingBallIsSpreadOverItsPathWithItsIntensityKept) {
  const BlurRun sharp = renderBall("none", ""), one = renderBall("one", "motion_blur = 1");
  const BlurRun blurred = renderBall("eight", "motion_blur = 8");
  EXPECT_EQ(one.pngs, sharp.pngs) << "motion_blur = 1 is no blur, bit for bit";
  EXPECT_EQ(blurred.trace, sharp.trace) << "the simulation is the same with motion blur";
  EXPECT_EQ(blurred.pngs[0], sharp.pngs[0]) << "frame 0 has no interval before it";

  // Frame 2: sub-frames at x = 0.075 .. 0.6 m (j/8 of the interval from x = 0).
  const CameraSpec cam = camera({0.0f, 0.0f, 4.0f}, {0.0f, 0.0f, 0.0f});
  const float start = projectToImage(cam, kW, kH, {0.075f, 0.0f, 0.0f}).x;
  const float end = projectToImage(cam, kW, kH, {0.6f, 0.0f, 0.0f}).x;
  const float rpx = 0.05f / pixelMetres(cam, 4.0f);
  const std::vector<long long> b = columnSums(blurred.last), s = columnSums(sharp.last);
  long long sumBlurred = 0, sumSharp = 0;
  int sharpColumns = 0;
  for (int x = 0; x < kW; ++x) {
    const auto i = static_cast<std::size_t>(x);
    sumBlurred += b[i];
    sumSharp += s[i];
    sharpColumns += s[i] > 0;
    const float c = float(x) + 0.5f;
    if (c > start && c < end) {
      EXPECT_GT(b[i], 0) << "column " << x << ": the streak is whole";
    }
    if (c < start - rpx - 1.5f || c > end + rpx + 1.5f) {
      EXPECT_EQ(b[i], 0) << "column " << x;
    }
  }
  EXPECT_LT(sharpColumns, int(2.0f * rpx + 4.0f)) << "without blur: the ball only";
  EXPECT_NEAR(double(sumBlurred) / double(sumSharp), 1.0, 0.08) << "intensity is conserved";
  expectGolden("motion_blur", blurred.last);
}

TEST(MotionBlur, BadValuesCompareLanesAndTheFrameCacheAreRefused) {
  EXPECT_CONTAINS(testutil::errorOf(testutil::kHead + "[render]\nmotion_blur = 0\n"),
                  "bad.toml:4:15");
  EXPECT_CONTAINS(testutil::errorOf(testutil::kHead + "[render]\nmotion_blur = 17\n"),
                  "motion_blur");
  EXPECT_CONTAINS(
      testutil::errorOf(testutil::kHead + "[render]\nmotion_blur = 4\n[compare]\nintegrators = "
                                          "[\"euler\", \"rk4\"]\n"),
      "not supported with [compare]");
  const fs::path dir = testutil::freshDir("look_blur_cache");
  const std::string scene = testutil::writeFile(dir / "blur.toml", movingBall("motion_blur = 4"));
  const std::string cache = (dir / "cache").string();
  ASSERT_EQ(testutil::run("simulate " + scene + " -q --cache " + cache).status, 0);
  const testutil::CliResult r = testutil::run("render " + scene + " -q --no-video --from-cache " +
                                              cache + " -o " + (dir / "out").string());
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_CONTAINS(r.out, "motion_blur = 4 needs the simulation between frames");
  EXPECT_CONTAINS(testutil::readFile(fs::path(cache) / "manifest"), "motion_blur=4");
}

// ---- scene keys ---------------------------------------------------------------------------

TEST(LookKeys, AreReadAndBadValuesNameFileLineAndColumn) {
  const SceneSpec s = parseSceneText(testutil::kHead +
                                         "[render]\ndrop_shadows = false\ndrop_lines = true\n"
                                         "drop_line_min_height = 0.5\nmin_splat = false\n",
                                     "t.toml");
  EXPECT_FALSE(s.render.dropShadows);
  EXPECT_TRUE(s.render.dropLines);
  EXPECT_EQ(s.render.dropLineMinHeight, 0.5f);
  EXPECT_FALSE(s.render.minSplat);
  const SceneSpec defaults = parseSceneText(testutil::kHead, "t.toml");
  EXPECT_TRUE(defaults.render.dropShadows);
  EXPECT_FALSE(defaults.render.dropLines);
  EXPECT_TRUE(defaults.render.minSplat);

  const std::string bad =
      testutil::errorOf(testutil::kHead + "[render]\ndrop_line_min_height = -1.0\n");
  EXPECT_CONTAINS(bad, "bad.toml:4:");
  EXPECT_CONTAINS(bad, "drop_line_min_height");
  EXPECT_CONTAINS(testutil::errorOf(testutil::kHead + "[render]\nmin_splat = 1\n"),
                  "bad.toml:4:13");
  EXPECT_CONTAINS(testutil::errorOf(testutil::kHead + "[render]\ndrop_line = true\n"),
                  "drop_lines");  // the nearest name
}

TEST(LookGolden, DepthCuesMatchTheGoldenImage) { expectGolden("depth_cues", depthCuesPicture()); }

}  // namespace
}  // namespace partsim
