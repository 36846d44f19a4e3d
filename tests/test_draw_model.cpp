// test_draw_model.cpp — the model drawn ([render] springs, arrows, trail_particles): each
// key puts what it names into the picture and nothing else (mutation tests: pixels on the
// drawn line change, pixels away from it do not), strain colours follow their map, an
// arrow's tip is at x + scale·q, selective trails keep one history per chosen particle, the
// keys are validated, and golden images of drawn springs and of a plane collider's patch.
//
// Re-bless the golden images after an intended change:
//   PARTSIM_BLESS=1 build/test_draw_model --gtest_filter='DrawModelGolden.*'
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <functional>

#include "io/frame_cache.h"
#include "io/image_diff.h"
#include "io/png.h"
#include "render_test_helpers.h"
#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "test_helpers.h"

using namespace partsim;
using testutil::errorOf;
namespace fs = std::filesystem;

namespace {

constexpr int kW = 256, kH = 192;

// A still scene seen face-on from z = 3, no ground: what is drawn stands on the background.
std::string sceneText(const std::string& render, const std::string& body,
                      const std::string& forces = "") {
  return "[scene]\nname = \"t\"\nduration = 1.0\nfps = 30\n"
         "[camera]\neye = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\nfov = 45\n"
         "[render]\nwidth = 256\nheight = 192\nground = false\nshadows = false\n" +
         render + "\n" + forces + body;
}

std::string particle(const std::string& pos, const std::string& extra = "") {
  return "[[particle]]\nposition = " + pos + "\nradius = 0.04\ncolor = [0.9, 0.9, 0.9]\n" + extra +
         "\n";
}

// Two pinned beads 1 m apart on the x axis, joined by one spring of rest length `rest`.
std::string twoBeads(const std::string& render, double rest) {
  return sceneText(render, particle("[-0.5, 0.0, 0.0]", "pinned = true") +
                               particle("[0.5, 0.0, 0.0]", "pinned = true") +
                               "[[spring]]\na = 0\nb = 1\nrest = " + std::to_string(rest) + "\n");
}

// Builds the scene and runs it to frame `frames` (every frame filled, as the pipeline does),
// then renders that frame; `world` and `frame` (optional) receive what was drawn.
Image renderScene(const std::string& text, int frames = 0, Frame* frameOut = nullptr,
                  std::unique_ptr<World>* worldOut = nullptr) {
  const SceneSpec spec = parseSceneText(text, "draw.toml");
  std::unique_ptr<World> world = buildWorld(spec);
  Frame frame;
  for (int k = 0; k <= frames; ++k) {
    world->advanceTo(static_cast<double>(k) / spec.fps);
    frame.index = k;
    world->fillFrame(frame);
  }
  Image img = renderOnce(spec.render, spec.camera, frame);
  if (frameOut) *frameOut = frame;
  if (worldOut) *worldOut = std::move(world);
  return img;
}

CameraSpec theCamera() { return parseSceneText(sceneText("", ""), "c.toml").camera; }

glm::vec2 project(glm::vec3 p) { return projectToImage(theCamera(), kW, kH, p); }

bool samePixel(const Image& a, const Image& b, int x, int y) {
  const std::uint8_t *p = a.pixel(x, y), *q = b.pixel(x, y);
  return p[0] == q[0] && p[1] == q[1] && p[2] == q[2];
}
bool samePixel(const Image& a, const Image& b, glm::vec2 p) {
  return samePixel(a, b, static_cast<int>(p.x), static_cast<int>(p.y));
}

// Distance in pixels from pixel centre (x, y) to the segment a–b.
float distanceToSegment(int x, int y, glm::vec2 a, glm::vec2 b) {
  const glm::vec2 p(static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f);
  const float t = std::clamp(glm::dot(p - a, b - a) / glm::dot(b - a, b - a), 0.0f, 1.0f);
  return glm::length(p - (a + t * (b - a)));
}

// Pixels (x, y) that differ between a and b farther than `margin` pixels from every segment.
int changedAwayFrom(const Image& a, const Image& b,
                    const std::vector<std::pair<glm::vec2, glm::vec2>>& segments, float margin) {
  int n = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      bool near = false;
      for (const auto& [p, q] : segments) near = near || distanceToSegment(x, y, p, q) <= margin;
      if (!near && !samePixel(a, b, x, y)) ++n;
    }
  return n;
}

const std::uint8_t* at(const Image& img, glm::vec2 p) {
  return img.pixel(static_cast<int>(p.x), static_cast<int>(p.y));
}

bool isGrey(const std::uint8_t* p) {
  return std::max({p[0], p[1], p[2]}) - std::min({p[0], p[1], p[2]}) < 16 && p[0] > 100;
}

}  // namespace

// ---- springs ------------------------------------------------------------------------------

TEST(SpringLines, PixelsAlongTheSpringChangeAndPixelsAwayFromItDoNot) {
  const Image without = renderScene(twoBeads("", 1.0));
  Frame f;
  const Image with = renderScene(twoBeads("springs = \"lines\"\nspring_width = 6", 1.0), 0, &f);
  ASSERT_EQ(f.trails.size(), 1u);  // one layer: the spring lines
  EXPECT_EQ(f.trails[0].offsets, (std::vector<std::uint32_t>{0, 2}));
  const glm::vec2 a = project({-0.5f, 0.0f, 0.0f}), b = project({0.5f, 0.0f, 0.0f});
  // Between the beads (their radius is 0.04 of the 1 m gap), every sampled pixel changed.
  for (float t = 0.15f; t <= 0.85f; t += 0.05f)
    EXPECT_FALSE(samePixel(without, with, a + t * (b - a))) << "t = " << t;
  // Away from the segment (more than its 1.6 px half-width and the antialiased edge), none.
  EXPECT_EQ(changedAwayFrom(without, with, {{a, b}}, 3.0f), 0);
}

TEST(SpringLines, OnlyShownSpringsOfTheSceneAreDrawnAndNothingIsBuiltWithoutTheKey) {
  const std::string three = particle("[-0.5, 0.0, 0.0]") + particle("[0.0, 0.3, 0.0]") +
                            particle("[0.5, 0.0, 0.0]") + "[[spring]]\na = 0\nb = 1\n" +
                            "[[spring]]\na = 1\nb = 2\nshow = false\n";
  auto world = testutil::worldOf(sceneText("springs = \"lines\"", three));
  ASSERT_NE(world->springLines, nullptr);
  EXPECT_EQ(world->springLines->count(), 1u);
  auto plain = testutil::worldOf(sceneText("", three));
  EXPECT_EQ(plain->springLines, nullptr);
  EXPECT_EQ(plain->arrows, nullptr);
  Frame f;
  plain->fillFrame(f);
  EXPECT_TRUE(f.trails.empty());
  EXPECT_TRUE(f.arrows.empty());
}

TEST(StrainColors, NeutralAtRestRedStretchedBlueCompressedClampedBeyondTheRange) {
  const std::array<float, 3> grey{0.5f, 0.5f, 0.5f};
  EXPECT_EQ(StrainColors::at(0.0, 0.1, grey), grey);
  EXPECT_EQ(StrainColors::at(0.1, 0.1, grey), StrainColors::kStretched);
  EXPECT_EQ(StrainColors::at(-0.1, 0.1, grey), StrainColors::kCompressed);
  EXPECT_EQ(StrainColors::at(3.0, 0.1, grey), StrainColors::kStretched);
  EXPECT_EQ(StrainColors::at(-0.9, 0.1, grey), StrainColors::kCompressed);
  const auto half = StrainColors::at(0.05, 0.1, grey);  // halfway: the mean of the two
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(half[k], 0.5f * (grey[k] + StrainColors::kStretched[k]), 1e-6f);
}

TEST(SpringLines, StrainColourIsNeutralAtRestLengthRedStretchedAndBlueCompressed) {
  const std::string render = "springs = \"lines\"\nspring_color = \"strain\"\nspring_width = 10";
  const glm::vec2 mid = project({0.0f, 0.0f, 0.0f});
  const Image rest = renderScene(twoBeads(render, 1.0));         // strain 0
  const Image stretched = renderScene(twoBeads(render, 0.8));    // +25 %: past the range
  const Image compressed = renderScene(twoBeads(render, 1.25));  // -20 %
  EXPECT_TRUE(isGrey(at(rest, mid))) << int(at(rest, mid)[0]) << "," << int(at(rest, mid)[1]);
  EXPECT_TRUE(isRed(at(stretched, mid)));
  EXPECT_TRUE(isBlue(at(compressed, mid)));
  // Within the range: a 5 % stretch is half way from grey to red (strain_range 0.1).
  const Image slight = renderScene(twoBeads(render, 1.0 / 1.05));
  const std::uint8_t* s = at(slight, mid);
  EXPECT_GT(s[0], s[1] + 40);
  EXPECT_GT(s[1], at(stretched, mid)[1] + 40);
}

// ---- arrows -------------------------------------------------------------------------------

TEST(Arrows, TheTipIsAtXPlusScaleTimesVelocityAndNothingIsDrawnBeyondIt) {
  const std::string body = particle("[-0.3, -0.2, 0.0]", "velocity = [1.0, 0.5, 0.0]");
  const Image without = renderScene(sceneText("", body));
  Frame f;
  const Image with =
      renderScene(sceneText("arrows = \"velocity\"\narrow_particles = [0]\narrow_scale = 0.6\n"
                            "arrow_width = 6",
                            body),
                  0, &f);
  ASSERT_EQ(f.arrows.size(), 1u);
  const glm::vec3 x(-0.3f, -0.2f, 0.0f), tip = x + 0.6f * glm::vec3(1.0f, 0.5f, 0.0f);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(f.arrows[0].tail[k], x[k]);
    EXPECT_FLOAT_EQ(f.arrows[0].tip[k], tip[k]);
  }
  const glm::vec2 p0 = project(x), p1 = project(tip);
  const glm::vec2 along = glm::normalize(p1 - p0);
  EXPECT_FALSE(samePixel(without, with, p1 - 1.5f * along)) << "the tip";
  EXPECT_FALSE(samePixel(without, with, 0.5f * (p0 + p1))) << "the shaft";
  for (float d = 4.0f; d <= 30.0f; d += 2.0f)
    EXPECT_TRUE(samePixel(without, with, p1 + d * along)) << d << " px beyond the tip";
  // The head's barbs lie within 22 % of the length back from the tip, ±45 % of that across.
  const float len = glm::length(p1 - p0);
  const glm::vec2 across(-along.y, along.x);
  const glm::vec2 barbEnd = p1 - 0.22f * len * along, side = 0.45f * 0.22f * len * across;
  EXPECT_EQ(
      changedAwayFrom(without, with, {{p0, p1}, {p1, barbEnd + side}, {p1, barbEnd - side}}, 3.0f),
      0);
  EXPECT_FALSE(samePixel(without, with, p1 + 0.5f * (barbEnd + side - p1))) << "a barb";
}

TEST(Arrows, ForceArrowsShowTheForceAtTheFramesStateAndLeaveTheRunUnchanged) {
  // f = m g − k v: m = 2 kg, g = −9.81 y, k = 0.5, v = (1, 0, 0) at frame 0.
  const std::string body = particle("[0.0, 0.0, 0.0]", "velocity = [1.0, 0.0, 0.0]\nmass = 2.0");
  const std::string forces = "[[force]]\ntype = \"gravity\"\n[[force]]\ntype = \"drag\"\nk = 0.5\n";
  const std::string arrows = "arrows = \"force\"\narrow_particles = [0]\narrow_scale = 0.01";
  auto world = testutil::worldOf(sceneText(arrows, body, forces));
  Frame f;
  world->fillFrame(f);
  ASSERT_EQ(f.arrows.size(), 1u);
  EXPECT_FLOAT_EQ(f.arrows[0].tip[0], 0.01f * -0.5f);
  EXPECT_FLOAT_EQ(f.arrows[0].tip[1], 0.01f * 2.0f * -9.81f);
  EXPECT_EQ(f.arrows[0].tip[2], 0.0f);
  // The same run with and without force arrows: bit-identical states, same force calls.
  auto plain = testutil::worldOf(sceneText("", body, forces));
  Frame g;
  for (int k = 1; k <= 10; ++k) {
    world->advanceTo(k / 30.0);
    plain->advanceTo(k / 30.0);
    world->fillFrame(f);
    plain->fillFrame(g);
  }
  EXPECT_EQ(world->particles.x, plain->particles.x);
  EXPECT_EQ(world->particles.v, plain->particles.v);
  EXPECT_EQ(world->particles.forces()[0]->calls, plain->particles.forces()[0]->calls);
  EXPECT_EQ(f.positions, g.positions);
}

TEST(Arrows, EachCompareLaneDrawsItsOwnArrowsShiftedWithTheLane) {
  const std::string text =
      sceneText("arrows = \"velocity\"\narrow_particles = [0]",
                particle("[0.0, 0.0, 0.0]", "velocity = [0.0, 1.0, 0.0]") +
                    "[compare]\nintegrators = [\"euler\", \"rk4\"]\noffset = [1.0, 0.0, 0.0]\n");
  const SceneSpec spec = parseSceneText(text, "lanes.toml");
  auto lanes = buildLanes(spec);
  Frame f, scratch;
  fillLanesFrame(spec, lanes, f, scratch);
  ASSERT_EQ(f.arrows.size(), 2u);
  EXPECT_EQ(f.arrows[0].tail[0], -0.5f);
  EXPECT_EQ(f.arrows[1].tail[0], 0.5f);
  for (const ArrowDraw& a : f.arrows) EXPECT_FLOAT_EQ(a.tip[1], 0.1f);  // default scale 0.1
}

// ---- selective trails ---------------------------------------------------------------------

TEST(SelectiveTrails, OnlyTheChosenParticlesPathIsDrawnAndRemembered) {
  // Two particles falling side by side at 0.8 m/s (no gravity); after 15 frames each has
  // moved 0.4 m down.
  const std::string body = particle("[-0.5, 0.4, 0.0]", "velocity = [0.0, -0.8, 0.0]") +
                           particle("[0.5, 0.4, 0.0]", "velocity = [0.0, -0.8, 0.0]");
  const std::string trail = "trails = 30\ntrail_width = 6\n";
  const Image none = renderScene(sceneText("", body), 15);
  std::unique_ptr<World> all, one;
  const Image allTrails = renderScene(sceneText(trail, body), 15, nullptr, &all);
  Frame f;
  const Image oneTrail =
      renderScene(sceneText(trail + "trail_particles = [1]", body), 15, &f, &one);
  // Half way down each path (well above the particle now at y = 0).
  const glm::vec2 path0 = project({-0.5f, 0.25f, 0.0f}), path1 = project({0.5f, 0.25f, 0.0f});
  EXPECT_FALSE(samePixel(none, allTrails, path0));  // the probe sees a trail where there is one
  EXPECT_FALSE(samePixel(none, oneTrail, path1));
  EXPECT_TRUE(samePixel(none, oneTrail, path0));  // particle 0's path: nothing drawn
  const glm::vec2 top1 = project({0.5f, 0.4f, 0.0f}), now1 = project({0.5f, 0.0f, 0.0f});
  EXPECT_EQ(changedAwayFrom(none, oneTrail, {{top1, now1}}, 3.0f), 0);
  // One polyline, and a history for one particle only (two without the selection).
  ASSERT_EQ(f.trails.size(), 1u);
  EXPECT_EQ(f.trails[0].offsets.size(), 2u);
  EXPECT_EQ(one->trails->ringCount(), 1u);
  EXPECT_EQ(all->trails->ringCount(), 2u);
}

TEST(SelectiveTrails, ParticleAndRopeTrailKeysChooseTheirParticles) {
  const std::string body =
      particle("[0, 0, 0]") + particle("[1, 0, 0]", "trail = true") +
      "[[rope]]\nstart = [0, 1, 0]\nend = [1, 1, 0]\ncount = 4\ntrail = \"end\"\n" +
      "[[rope]]\nstart = [0, 2, 0]\nend = [1, 2, 0]\ncount = 2\ntrail = \"all\"\n" +
      "[[rope]]\nstart = [0, 3, 0]\nend = [1, 3, 0]\ncount = 2\ntrail = \"none\"\n";
  // particles: 0, 1, rope 2-5 (end 5), rope 6-7, rope 8-9; with trail_particles = [9, 0].
  const SceneSpec spec =
      parseSceneText(sceneText("trails = 4\ntrail_particles = [9, 0]", body), "e.toml");
  EXPECT_EQ(spec.draw.trailParticles, (std::vector<std::size_t>{0, 1, 5, 6, 7, 9}));
  EXPECT_CONTAINS(errorOf(sceneText("", particle("[0, 0, 0]", "trail = true"))),
                  "[[particle]] trail: has no effect without [render] trails = N");
  EXPECT_CONTAINS(errorOf(sceneText("trails = 4", "[[rope]]\ntrail = \"middle\"\n")),
                  "[[rope]] trail: expected one of");
}

TEST(SelectiveTrails, RepeatedIndicesCountOnce) {
  const std::string body = particle("[0, 0, 0]") + particle("[1, 0, 0]");
  const SceneSpec one =
      parseSceneText(sceneText("trails = 100\ntrail_particles = [1, 0, 1]", body), "m.toml");
  EXPECT_EQ(one.draw.trailParticles, (std::vector<std::size_t>{0, 1}));
}

// ---- validation ---------------------------------------------------------------------------

TEST(DrawModelKeys, BadValuesNameFileLineColumnTableAndKey) {
  const std::string two = particle("[0, 0, 0]") + particle("[1, 0, 0]");
  // sceneText puts [render] on line 9; the keys given here start on line 14.
  EXPECT_CONTAINS(errorOf(sceneText("arrows = \"velocity\"\narrow_particles = [0, 7]", two)),
                  "bad.toml:15:23: [render] arrow_particles: expected the index of one of the "
                  "scene's 2 particles");
  EXPECT_CONTAINS(errorOf(sceneText("arrows = \"velocity\"", two)),
                  "bad.toml:14:10: [render] arrows: needs arrow_particles");
  EXPECT_CONTAINS(errorOf(sceneText("arrow_scale = 2", two)),
                  "bad.toml:14:15: [render] arrow_scale: has no effect without arrows");
  EXPECT_CONTAINS(errorOf(sceneText("trail_particles = [1]", two)),
                  "[render] trail_particles: has no effect without trails = N");
  EXPECT_CONTAINS(errorOf(sceneText("trails = 5\ntrail_particles = [2]", two)),
                  "bad.toml:15:20: [render] trail_particles: expected the index");
  EXPECT_CONTAINS(errorOf(sceneText("trails = 5\ntrail_particles = [-1]", two)),
                  "[render] trail_particles: expected a particle index (an integer >= 0)");
  EXPECT_CONTAINS(errorOf(sceneText("trails = 5\ntrail_particles = []", two)),
                  "expected a non-empty array of particle indices");
  EXPECT_CONTAINS(errorOf(sceneText("springs = \"tubes\"", two)), "[render] springs: expected");
  EXPECT_CONTAINS(errorOf(sceneText("springs = \"lines\"\nspring_color = \"stress\"", two)),
                  "bad.toml:15:16: [render] spring_color: expected \"strain\" or a colour");
  EXPECT_CONTAINS(errorOf(sceneText("spring_width = 3", two)),
                  "[render] spring_width: has no effect without springs = \"lines\"");
  EXPECT_CONTAINS(errorOf(sceneText("springs = \"lines\"\nstrain_range = 0.2", two)),
                  "[render] strain_range: has no effect without spring_color = \"strain\"");
  EXPECT_CONTAINS(errorOf(sceneText("springs = \"lines\"\nspring_color = \"strain\"\n"
                                    "strain_range = 0",
                                    two)),
                  "[render] strain_range: expected a strain");
  EXPECT_CONTAINS(errorOf(sceneText("arrows = \"force\"\narrow_particles = [0]",
                                    two + "[[field]]\ntype = \"uniform\"\nvelocity = [1, 0, 0]\n")),
                  "[render] arrows: \"force\" has no forces to show in a velocity-field scene");
}

TEST(DrawModelKeys, ParticleIndicesCountRopesBlocksAndCloths) {
  const std::string body = particle("[0, 0, 0]") +
                           "[[rope]]\nstart = [0, 1, 0]\nend = [1, 1, 0]\ncount = 3\n"
                           "[[particles]]\ncount = 4\n";
  // 1 + 3 + 4 = 8 particles: index 7 is the block's last, 8 is past the end.
  EXPECT_NO_THROW(parseSceneText(sceneText("trails = 3\ntrail_particles = [7]", body), "ok.toml"));
  EXPECT_CONTAINS(errorOf(sceneText("trails = 3\ntrail_particles = [8]", body)),
                  "one of the scene's 8 particles");
}

// ---- the frame cache ----------------------------------------------------------------------

TEST(DrawModelCache, ArrowsAndSpringLinesRoundTripBitForBit) {
  Frame f;
  auto world = testutil::worldOf(sceneText(
      "springs = \"lines\"\nspring_color = \"strain\"\narrows = \"velocity\"\n"
      "arrow_particles = [1]\narrow_width = 3.5\narrow_color = [0.1, 0.2, 0.3]",
      particle("[0, 0, 0]", "velocity = [0.25, 0.5, 1.0]") +
          particle("[0.5, 0, 0]", "velocity = [0.1, 0.2, 0.3]") + "[[spring]]\na = 0\nb = 1\n"));
  world->fillFrame(f);
  Frame back;
  TraceRows rows, rowsBack;
  decodeFrame(encodeFrame(f, rows, 7), "f", back, rowsBack);
  ASSERT_EQ(back.arrows.size(), 1u);
  EXPECT_EQ(back.arrows[0].tail, f.arrows[0].tail);
  EXPECT_EQ(back.arrows[0].tip, f.arrows[0].tip);
  EXPECT_EQ(back.arrows[0].color, f.arrows[0].color);
  EXPECT_EQ(back.arrows[0].width, 3.5f);
  ASSERT_EQ(back.trails.size(), 1u);
  EXPECT_EQ(back.trails[0].points, f.trails[0].points);
  EXPECT_EQ(back.trails[0].colors, f.trails[0].colors);
  EXPECT_FALSE(back.trails[0].fade);
}

// `render --from-cache` draws the cached arrows, spring lines and selective trails: the same
// pixels as rendering the scene directly.
TEST(DrawModelCache, RenderFromCacheDrawsTheSamePicture) {
  const fs::path dir = testutil::freshDir("draw_model_cache");
  const std::string scene = testutil::writeFile(
      dir / "s.toml",
      sceneText("springs = \"lines\"\nspring_color = \"strain\"\narrows = \"velocity\"\n"
                "arrow_particles = [1]\ntrails = 10\ntrail_particles = [1]",
                particle("[-0.5, 0.0, 0.0]", "pinned = true") +
                    particle("[0.3, 0.0, 0.0]", "velocity = [0.0, 1.0, 0.0]") +
                    "[[spring]]\na = 0\nb = 1\nks = 5\n"));
  const std::string flags = " --duration 0.3 --no-video --quiet ";
  ASSERT_EQ(testutil::run("render " + scene + flags + "-o " + (dir / "direct").string()).status, 0);
  ASSERT_EQ(
      testutil::run("simulate " + scene + " --duration 0.3 --quiet --cache " + (dir / "c").string())
          .status,
      0);
  ASSERT_EQ(testutil::run("render " + scene + flags + "--from-cache " + (dir / "c").string() +
                          " -o " + (dir / "cached").string())
                .status,
            0);
  const Image a = readPng((dir / "direct" / "frame_00009.png").string());
  const Image b = readPng((dir / "cached" / "frame_00009.png").string());
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a.rgba, b.rgba);
}

// `check` estimates the trail memory of the chosen particles only: 1 of 10 is a tenth.
TEST(SelectiveTrails, CheckEstimatesTheHistoryOfTheChosenParticlesOnly) {
  const fs::path dir = testutil::freshDir("draw_model_memory");
  std::string body;
  for (int i = 0; i < 10; ++i) {
    std::string at = "[0.0, 0.0, 0.0]";
    at[1] = static_cast<char>('0' + i);  // x = 0 ... 9 m
    body += particle(at);
  }
  const auto trailBytes = [&](const std::string& render) {
    const std::string scene = testutil::writeFile(dir / "m.toml", sceneText(render, body));
    const testutil::CliResult r = testutil::run("check " + scene);
    EXPECT_EQ(r.status, 0) << r.out;
    const std::size_t at = r.out.find("trails ");
    if (at == std::string::npos) return -1.0;
    const double value = std::stod(r.out.substr(at + 7));
    const std::string unit = r.out.substr(r.out.find(' ', at + 7) + 1, 2);
    return value * (unit == "KB" ? 1e3 : unit == "MB" ? 1e6 : 1.0);
  };
  const double all = trailBytes("trails = 100"),
               one = trailBytes("trails = 100\ntrail_particles = [4]");
  ASSERT_GT(all, 0.0);
  EXPECT_NEAR(one, all / 10.0, all * 1e-3);
}

// ---- golden images ------------------------------------------------------------------------

namespace {

const fs::path kGoldenDir = fs::path(PARTSIM_SOURCE_DIR) / "tests" / "golden" / "draw-model";

// A zig-zag of five beads seen from above and in front, on the ground: four springs at
// rest, stretched 15 %, compressed 15 % and stretched 5 %, coloured by strain; a force arrow
// on the free middle bead (gravity, 0.2 kg).
std::string springsGoldenScene(const std::string& extra = "") {
  std::string body;
  const char* xs[] = {"-0.8", "-0.4", "0.0", "0.4", "0.8"};
  for (int i = 0; i < 5; ++i)
    body += "[[particle]]\nposition = [" + std::string(xs[i]) + ", " + (i % 2 ? "0.7" : "0.4") +
            ", 0.0]\nradius = 0.05\nmass = 0.2\ncolor = [0.95, 0.6, 0.25]\npinned = " +
            (i == 2 ? "false" : "true") + "\n";
  const double gap = std::hypot(0.4, 0.3);
  const double rests[] = {gap, gap / 1.15, gap / 0.85, gap / 1.05};
  for (int i = 0; i < 4; ++i)
    body += "[[spring]]\na = " + std::to_string(i) + "\nb = " + std::to_string(i + 1) +
            "\nks = 0\nkd = 0\nrest = " + std::to_string(rests[i]) + "\n";
  return "[scene]\nname = \"g\"\n[camera]\neye = [0.0, 1.2, 2.6]\ntarget = [0.0, 0.5, 0.0]\n"
         "[render]\nwidth = 256\nheight = 192\nsprings = \"lines\"\nspring_color = \"strain\"\n"
         "spring_width = 4\narrows = \"force\"\narrow_particles = [2]\narrow_scale = 0.15\n"
         "arrow_width = 3\n" +
         extra + "[[force]]\ntype = \"gravity\"\n" + body;
}

// A tilted translucent plane patch and an opaque one, with a ball in front of each.
std::string planeGoldenScene() {
  return "[scene]\nname = \"p\"\n[camera]\neye = [0.0, 1.5, 3.5]\ntarget = [0.0, 0.6, 0.0]\n"
         "[render]\nwidth = 256\nheight = 192\n"
         "[[collider]]\ntype = \"plane\"\npoint = [-0.6, 0.6, 0.0]\nnormal = [1.0, 0.3, 0.4]\n"
         "show = true\nsize = [1.0, 1.2]\ncolor = [0.3, 0.8, 0.5]\n"
         "[[collider]]\ntype = \"plane\"\npoint = [0.6, 0.6, 0.0]\nnormal = [-1.0, 0.2, 0.5]\n"
         "show = true\nsize = [1.0, 1.2]\ncolor = [0.6, 0.7, 0.95]\nopacity = 0.35\n" +
         particle("[-0.3, 0.5, 0.4]") + particle("[0.35, 0.5, 0.3]");
}

Image renderSpecText(const std::string& text, const std::function<void(Frame&)>& mutate = {}) {
  const SceneSpec spec = parseSceneText(text, "golden.toml");
  auto world = buildWorld(spec);
  Frame f;
  world->fillFrame(f);
  if (mutate) mutate(f);
  return renderOnce(spec.render, spec.camera, f);
}

bool withinTolerance(const Image& a, const Image& b) {
  return compareImages(a, b, 8).differing <= 2;  // test_golden.cpp's rule
}

void expectGolden(const std::string& name, const Image& actual) {
  const fs::path golden = kGoldenDir / (name + ".png");
  if (std::getenv("PARTSIM_BLESS")) {
    fs::create_directories(kGoldenDir);
    writePng(golden.string(), actual);
    GTEST_SKIP() << "blessed " << golden;
  }
  ASSERT_TRUE(fs::exists(golden)) << golden << " is missing: bless it (see the file's header)";
  const Image want = readPng(golden.string());
  const DiffMetrics m = compareImages(want, actual, 8);
  if (m.differing > 2) {
    const fs::path a = testutil::freshDir("draw_model_" + name) / (name + "_actual.png");
    writePng(a.string(), actual);
    FAIL() << name << " differs from " << golden << ": " << formatMetrics(m) << "\n  actual: " << a;
  }
}

}  // namespace

TEST(DrawModelGolden, DrawnSpringsByStrainAndAForceArrow) {
  const Image actual = renderSpecText(springsGoldenScene());
  expectGolden("springs-strain", actual);
  // The tolerance sees the model: without the spring lines, or without the arrow, it fails.
  const Image want = readPng((kGoldenDir / "springs-strain.png").string());
  EXPECT_FALSE(withinTolerance(
      want, renderSpecText(springsGoldenScene(), [](Frame& f) { f.trails.clear(); })));
  EXPECT_FALSE(withinTolerance(
      want, renderSpecText(springsGoldenScene(), [](Frame& f) { f.arrows.clear(); })));
  // Nor does one colour for every spring pass for the strain colours.
  EXPECT_FALSE(withinTolerance(want, renderSpecText(springsGoldenScene(), [](Frame& f) {
                                 auto& c = f.trails[0].colors;
                                 for (std::size_t i = 0; i < c.size(); ++i) c[i] = c[i % 3];
                               })));
}

TEST(DrawModelGolden, PlaneColliderPatchesOpaqueAndTranslucent) {
  const Image actual = renderSpecText(planeGoldenScene());
  expectGolden("plane-patches", actual);
  const Image want = readPng((kGoldenDir / "plane-patches.png").string());
  EXPECT_FALSE(withinTolerance(want, renderSpecText(planeGoldenScene(), [](Frame& f) {
                                 f.planes.pop_back();  // the translucent patch
                               })));
}
