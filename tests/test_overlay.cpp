// test_overlay.cpp — text in the picture (app/overlay.h, io/overlay_draw.h): the corner box,
// the [compare] lane labels and the colour bar. A golden image of the overlay drawn on a fixed
// picture (no renderer: it stays valid when the 3-D picture changes), and mutation tests that
// prove the text is in the frame: the CLI's frame is the renderer's frame plus the overlay,
// different only inside the overlay's boxes; a different title changes the box; the glyphs are
// at least 1.5 % of the height; each lane's label lies under that lane in the rendered picture;
// the colour bar's ends have the ramp's end colours. Then the keys' and flags' errors, and the
// frame cache carrying the overlay flags to `render --from-cache`.
//
// Re-bless the golden after an intended change:  PARTSIM_BLESS=1 ctest --test-dir build -R Overlay
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "app/overlay.h"
#include "io/image_diff.h"
#include "io/png.h"
#include "scene/overrides.h"
#include "test_helpers.h"

using namespace partsim;
using namespace testutil;
namespace fs = std::filesystem;

namespace {

// Three lanes of one red, still ball each (speed 0: the first colour of its speed ramp), a
// title and a caption: all three parts of the overlay.
const std::string kLanesScene = R"([scene]
name = "overlay-lanes"
duration = 2.0
fps = 30

[solver]
integrator = "rk4"
dt = 0.01

[compare]
integrators = ["euler", "rk4", "verlet"]
offset = [1.6, 0.0, 0.0]

[camera]
eye = [0.0, 1.2, 5.0]
target = [0.0, 0.6, 0.0]
fov = 45.0

[render]
width = 256
height = 192
ground = false
shadows = false
background = [0.3, 0.3, 0.35]

[overlay]
title = "Overlay test"
captions = ["a caption"]

[[particles]]
count = 1
shape = "box"
min = [0.0, 0.8, 0.0]
max = [0.0, 0.8, 0.0]
radius = 0.15
color_by = "speed"
speed_range = [0.0, 2.0]
colors = [[1.0, 0.0, 0.0], [0.0, 0.2, 1.0]]
)";

const std::string kPlainScene = R"([scene]
name = "overlay-plain"
duration = 1.0
[render]
width = 160
height = 120
[[particle]]
position = [0.0, 0.5, 0.0]
)";

SceneSpec lanesSpec(const std::string& extra = "", const std::string& text = kLanesScene) {
  return parseSceneText(text + extra, "lanes.toml");
}

// A picture with structure (a gradient), so that the box's translucency shows in the golden.
Image gradient(int w, int h) {
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      p[0] = static_cast<std::uint8_t>(255 * x / (w - 1));
      p[1] = static_cast<std::uint8_t>(255 * y / (h - 1));
      p[2] = 128, p[3] = 255;
    }
  return img;
}

Image withOverlay(const SceneSpec& spec, Image img, int frame,
                  FrameOverlay::Placed* placed = nullptr) {
  auto overlay = FrameOverlay::make(spec);
  EXPECT_NE(overlay, nullptr);
  if (!overlay) return img;
  overlay->draw(img, frame);
  if (placed) *placed = overlay->placed();
  return img;
}

bool differs(const Image& a, const Image& b, int x, int y) {
  const std::uint8_t *p = a.pixel(x, y), *q = b.pixel(x, y);
  return p[0] != q[0] || p[1] != q[1] || p[2] != q[2];
}

// The pixels where a and b differ: how many inside `rects`, how many outside them.
struct DiffSplit {
  long inside = 0, outside = 0;
};
DiffSplit splitDiff(const Image& a, const Image& b, const std::vector<Rect>& rects) {
  DiffSplit d;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      if (!differs(a, b, x, y)) continue;
      bool in = false;
      for (const Rect& r : rects) in = in || r.contains(x, y);
      (in ? d.inside : d.outside) += 1;
    }
  return d;
}
long diffIn(const Image& a, const Image& b, const Rect& r) { return splitDiff(a, b, {r}).inside; }

std::vector<Rect> allRects(const FrameOverlay::Placed& p) {
  std::vector<Rect> r{p.box, p.colorBar};
  r.insert(r.end(), p.lanes.begin(), p.lanes.end());
  return r;
}

// Rows [top, bottom] holding a pixel brighter than 200 in every channel inside `r` (text).
void textRows(const Image& img, const Rect& r, int& top, int& bottom) {
  top = img.height, bottom = -1;
  for (int y = r.y; y < r.y + r.h; ++y)
    for (int x = r.x; x < r.x + r.w; ++x) {
      const std::uint8_t* p = img.pixel(x, y);
      if (p[0] > 200 && p[1] > 200 && p[2] > 200)
        top = std::min(top, y), bottom = std::max(bottom, y);
    }
}

fs::path writeScene(const fs::path& dir, const std::string& name, const std::string& text) {
  return writeFile(dir / name, text);
}

Image renderFrame(const fs::path& scene, const fs::path& out, const std::string& flags,
                  int frame = 45) {
  const CliResult r = run("render " + scene.string() + " --frames " + std::to_string(frame) +
                          " --no-video -q -o " + out.string() + " " + flags);
  EXPECT_EQ(r.status, 0) << r.out;
  char name[32];
  std::snprintf(name, sizeof name, "frame_%05d.png", frame);
  return readPng((out / name).string());
}

}  // namespace

// ---- the golden -------------------------------------------------------------------------------

TEST(OverlayGolden, CornerBoxLaneLabelsAndColourBarMatchTheGolden) {
  const SceneSpec spec = lanesSpec();
  const Image actual = withOverlay(spec, gradient(256, 192), 45);
  const fs::path golden = fs::path(PARTSIM_SOURCE_DIR) / "tests" / "golden" / "overlay.png";
  if (std::getenv("PARTSIM_BLESS")) {
    writePng(golden.string(), actual);
    GTEST_SKIP() << "blessed " << golden;
  }
  ASSERT_TRUE(fs::exists(golden)) << golden << " is missing: run PARTSIM_BLESS=1 ctest -R Overlay";
  const Image want = readPng(golden.string());
  // CPU integer drawing: exactly the same pixels on every machine.
  const DiffMetrics m = compareImages(want, actual, 0);
  EXPECT_EQ(m.differing, 0u) << formatMetrics(m);
}

// ---- mutation tests ---------------------------------------------------------------------------

// The CLI's frame is the renderer's frame (--no-overlay) with the overlay drawn on it, pixel
// for pixel; they differ inside every part's box and nowhere else.
TEST(Overlay, TheCliFrameIsTheRendererFramePlusTheOverlayInsideItsBoxesOnly) {
  const fs::path dir = freshDir("overlay_cli");
  const fs::path scene = writeScene(dir, "lanes.toml", kLanesScene);
  const Image with = renderFrame(scene, dir / "with", "");
  const Image without = renderFrame(scene, dir / "without", "--no-overlay");
  ASSERT_EQ(with.width, 256);
  FrameOverlay::Placed placed;
  const Image drawn = withOverlay(lanesSpec(), without, 45, &placed);
  EXPECT_EQ(drawn.rgba, with.rgba) << "the CLI did not draw the overlay on the renderer's frame";

  const DiffSplit d = splitDiff(with, without, allRects(placed));
  EXPECT_EQ(d.outside, 0) << "pixels changed outside the overlay's boxes";
  for (const Rect& r : allRects(placed)) {
    ASSERT_GT(r.w * r.h, 0);
    EXPECT_GT(diffIn(with, without, r), r.w * r.h / 2) << "a box is not drawn (dark box)";
  }
}

TEST(Overlay, ADifferentTitleOrTimeChangesPixelsInTheBoxOnly) {
  const Image base = gradient(320, 180);
  FrameOverlay::Placed pa, pb;
  SceneSpec one = lanesSpec(), other = lanesSpec();
  one.overlay.title = "Take 1";
  other.overlay.title = "Take 2";  // one digit (digits are equally wide)
  const Image a = withOverlay(one, base, 10, &pa);
  const Image b = withOverlay(other, base, 10, &pb);
  EXPECT_EQ(pa.box.w, pb.box.w);
  EXPECT_GT(diffIn(a, b, pa.box), 10) << "the title is not in the picture";
  EXPECT_EQ(splitDiff(a, b, {pa.box}).outside, 0);
  const Image later = withOverlay(one, base, 11, &pb);  // t = 0.33 s -> 0.37 s
  EXPECT_GT(diffIn(a, later, pa.box), 5) << "the time is not in the picture";
  EXPECT_EQ(splitDiff(a, later, {pa.box}).outside, 0);
  EXPECT_EQ(pa.box.w, pb.box.w) << "the box changes size with the time";
}

// Capitals (H: 7 font units, no descender) measured in the picture: at least 1.5 % of the
// frame height at 360 and 1080 rows; the title larger.
TEST(Overlay, GlyphHeightIsAtLeastOneAndAHalfPercentOfTheFrameHeight) {
  for (const int h : {360, 1080}) {
    const int w = h * 16 / 9;
    for (const bool title : {false, true}) {
      SceneSpec s = parseSceneText(kPlainScene +
                                       std::string("[overlay]\ntime = false\nsolver = "
                                                   "false\n") +
                                       (title ? "title = \"HHHH\"\n" : "captions = [\"HHHH\"]\n"),
                                   "h.toml");
      Image black(w, h);
      FrameOverlay::Placed p;
      const Image img = withOverlay(s, black, 0, &p);
      int top = 0, bottom = 0;
      textRows(img, p.box, top, bottom);
      const int glyph = bottom - top + 1;
      EXPECT_GE(glyph, 0.015 * h) << h << " rows" << (title ? ", title" : "");
      EXPECT_LE(glyph, 0.05 * h) << h << " rows" << (title ? ", title" : "");
      const OverlayMetrics m = OverlayMetrics::forHeight(h);
      EXPECT_EQ(glyph, 7 * (title ? m.titleScale : m.scale));
    }
  }
}

// The box is translucent and dark: a white picture stays 40 % bright where no text is.
TEST(Overlay, TheBoxDarkensThePictureBehindTheText) {
  Image white(320, 180);
  std::fill(white.rgba.begin(), white.rgba.end(), std::uint8_t{255});
  FrameOverlay::Placed p;
  const Image img = withOverlay(lanesSpec(), white, 0, &p);
  const std::uint8_t* corner = img.pixel(p.box.x, p.box.y);  // inside the pad: no text
  EXPECT_EQ(corner[0], 102);
  EXPECT_EQ(corner[1], 102);
  EXPECT_EQ(corner[2], 102);
}

// In the rendered picture, each lane's ball (red pixels) is directly above its label: the
// label's columns hold the ball's centre and its top is below the ball's lowest row; the
// labels are the lanes' integrators, left to right.
TEST(Overlay, EachLaneLabelLiesUnderItsLane) {
  const fs::path dir = freshDir("overlay_lanes");
  const fs::path scene = writeScene(dir, "lanes.toml", kLanesScene);
  const Image img = renderFrame(scene, dir / "frames", "--no-overlay", 0);
  FrameOverlay::Placed placed;
  const Image drawn = withOverlay(lanesSpec(), img, 0, &placed);
  ASSERT_EQ(placed.lanes.size(), 3u);
  // The red balls: columns grouped into the three lanes by the thirds of the picture.
  std::array<long, 3> sumX{}, count{};
  std::array<int, 3> lowest{-1, -1, -1};
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* p = img.pixel(x, y);
      if (!(p[0] > 120 && p[1] < 60 && p[2] < 60)) continue;
      const auto lane = static_cast<std::size_t>(3 * x / img.width);
      sumX[lane] += x, count[lane] += 1, lowest[lane] = std::max(lowest[lane], y);
    }
  for (std::size_t k = 0; k < 3; ++k) {
    ASSERT_GT(count[k], 20) << "lane " << k << " has no ball in the picture";
    const auto cx = static_cast<int>(sumX[k] / count[k]);
    const Rect& r = placed.lanes[k];
    EXPECT_TRUE(cx >= r.x && cx < r.x + r.w)
        << "lane " << k << ": ball at x = " << cx << ", label at " << r.x << ".." << r.x + r.w;
    EXPECT_GT(r.y, lowest[k]) << "lane " << k << ": the label is not under the ball";
    EXPECT_LT(r.y, lowest[k] + img.height / 8) << "lane " << k << ": the label is far below";
    EXPECT_GT(diffIn(img, drawn, r), 20);
  }
  // The text is each lane's own: euler, rk4, verlet differ in width (stb_easy_font widths).
  EXPECT_EQ(placed.lanes[0].w, textBoxSize({{"euler", OverlayMetrics::forHeight(192).titleScale}},
                                           OverlayMetrics::forHeight(192))
                                   .w);
  EXPECT_NE(placed.lanes[0].w, placed.lanes[1].w);
  // Lanes beside the frame get no label (not one pushed to the frame's edge).
  SceneSpec wide = lanesSpec();
  wide.compareOffset = {50.0, 0.0, 0.0};
  FrameOverlay::Placed p;
  withOverlay(wide, img, 0, &p);
  EXPECT_EQ(p.lanes[0].w, 0);
  EXPECT_GT(p.lanes[1].w, 0);
  EXPECT_EQ(p.lanes[2].w, 0);
  // lane_labels = false: no labels (and with the box and bar off too, no overlay at all).
  SceneSpec off = lanesSpec();
  off.overlay.laneLabels = off.overlay.box = off.overlay.colorBar = false;
  EXPECT_EQ(FrameOverlay::make(off), nullptr);
}

// The colour bar's ramp runs from the ramp's first colour at its left end to its last at its
// right end, in 8-bit (255 × the colour, rounded).
TEST(Overlay, TheColourBarsEndsHaveTheRampsEndColours) {
  Image black(256, 192);
  FrameOverlay::Placed placed;
  const SceneSpec spec = lanesSpec();
  const Image img = withOverlay(spec, black, 0, &placed);
  ASSERT_GT(placed.colorBar.w, 0);
  const ColorBarSpec bar{"speed (m/s)", "0", "2", spec.blocks[0].coloring.colors};
  const Rect ramp = colorBarRamp(bar, OverlayMetrics::forHeight(192), placed.colorBar);
  const int y = ramp.y + ramp.h / 2;
  const std::uint8_t *left = img.pixel(ramp.x, y), *right = img.pixel(ramp.x + ramp.w - 1, y);
  EXPECT_EQ((Rgb8{left[0], left[1], left[2]}), (Rgb8{255, 0, 0}));
  EXPECT_EQ((Rgb8{right[0], right[1], right[2]}), (Rgb8{0, 51, 255}));
  const std::uint8_t* mid = img.pixel(ramp.x + ramp.w / 2, y);  // half way: a blend
  EXPECT_NEAR(mid[0], 128, 3);
  EXPECT_NEAR(mid[2], 128, 3);
  // In the bottom-right corner, clear of the corner box (top-left).
  EXPECT_EQ(placed.colorBar.x + placed.colorBar.w + OverlayMetrics::forHeight(192).margin, 256);
  // color_bar = false: none.
  SceneSpec off = spec;
  off.overlay.colorBar = false;
  withOverlay(off, black, 0, &placed);
  EXPECT_EQ(placed.colorBar.w, 0);
}

// A scene without [overlay], lanes or a speed/age colouring draws nothing: no overlay object,
// and its CLI frame is byte-identical to the --no-overlay one.
TEST(Overlay, NothingIsDrawnWithoutOverlayLanesOrAColourBar) {
  const SceneSpec plain = parseSceneText(kPlainScene, "plain.toml");
  EXPECT_EQ(FrameOverlay::make(plain), nullptr);
  const fs::path dir = freshDir("overlay_plain");
  const fs::path scene = writeScene(dir, "plain.toml", kPlainScene);
  const Image a = renderFrame(scene, dir / "a", "", 3);
  const Image b = renderFrame(scene, dir / "b", "--no-overlay", 3);
  EXPECT_EQ(a.rgba, b.rgba);
  // --overlay (the box alone) changes pixels in the top-left corner only.
  const Image c = renderFrame(scene, dir / "c", "--overlay", 3);
  FrameOverlay::Placed p;
  Overrides o;
  o.overlay.on = true;
  const Image drawn = withOverlay(loadScene(scene.string(), o), a, 3, &p);
  EXPECT_EQ(drawn.rgba, c.rgba);
  EXPECT_EQ(p.box.x, OverlayMetrics::forHeight(120).margin);
  EXPECT_EQ(p.box.y, OverlayMetrics::forHeight(120).margin);
}

// --overlay-corner puts the box in that corner, --title replaces the scene's title.
TEST(Overlay, FlagsOverrideTheSceneAndPlaceTheBox) {
  Overrides o;
  o.overlay.corner = "bottom-right";
  o.overlay.title = "From the flag";
  o.overlay.captions = {"one", "two"};
  const fs::path dir = freshDir("overlay_flags");
  const SceneSpec s = loadScene(writeScene(dir, "lanes.toml", kLanesScene).string(), o);
  EXPECT_EQ(s.overlay.title, "From the flag");
  EXPECT_EQ(s.overlay.captions, (std::vector<std::string>{"one", "two"}));
  FrameOverlay::Placed p;
  withOverlay(s, Image(256, 192), 0, &p);
  const int m = OverlayMetrics::forHeight(192).margin;
  EXPECT_EQ(p.box.x + p.box.w + m, 256);
  EXPECT_EQ(p.box.y + p.box.h + m, 192);
  EXPECT_EQ(p.colorBar.x, m) << "the colour bar moves to the bottom-left";
}

// ---- errors -----------------------------------------------------------------------------------

TEST(OverlayErrors, BadKeysNameFileLineColumnTableAndKey) {
  const std::string head = kHead + "[overlay]\n";
  EXPECT_EQ(errorOf(head + "corner = \"middle\"\n"),
            "bad.toml:4:10: [overlay] corner: expected one of top-left | top-right | bottom-left "
            "| bottom-right, got \"middle\"");
  EXPECT_EQ(errorOf(head + "titel = \"a\"\n"),
            "bad.toml:4:1: [overlay] titel: unknown key; did you mean 'title'?");
  EXPECT_EQ(errorOf(head + "title = 3\n"),
            "bad.toml:4:9: [overlay] title: expected a string, got the integer 3");
  EXPECT_CONTAINS(errorOf(head + "title = \"caf\\u00e9\"\n"),
                  "bad.toml:4:9: [overlay] title: expected printable ASCII");
  EXPECT_CONTAINS(errorOf(head + "title = \"" + std::string(121, 'a') + "\"\n"),
                  "expected at most 120 characters, got 121");
  EXPECT_CONTAINS(errorOf(head + "captions = [\"a\", 2]\n"),
                  "bad.toml:4:18: [overlay] captions: expected a string");
  std::string nine = "captions = [\"a\"";
  for (int k = 0; k < 8; ++k) nine += ", \"a\"";
  EXPECT_CONTAINS(errorOf(head + nine + "]\n"),
                  "bad.toml:4:12: [overlay] captions: expected an array of at most 8");
  EXPECT_CONTAINS(errorOf(head + "lane_label_at = [0, 1]\n"),
                  "bad.toml:4:17: [overlay] lane_label_at");
  EXPECT_CONTAINS(errorOf(head + "color_bar = \"yes\"\n"), "bad.toml:4:13: [overlay] color_bar");
}

TEST(OverlayErrors, BadFlagsExitTwo) {
  const std::string scene = scenePath("orbit-compare");
  const std::string out = " -o " + freshDir("overlay_flag_errors").string();
  const CliResult corner = run("render " + scene + " --overlay-corner middle --frames 0" + out);
  EXPECT_EQ(corner.status, 2) << corner.out;
  EXPECT_NE(corner.out.find("--overlay-corner: expected one of top-left"), std::string::npos)
      << corner.out;
  const CliResult both = run("render " + scene + " --no-overlay --title x --frames 0" + out);
  EXPECT_EQ(both.status, 2);
  EXPECT_NE(both.out.find("--no-overlay: contradicts --title"), std::string::npos) << both.out;
  const CliResult text =
      run("render " + scene + " --caption \"$(printf 'tab\\there')\" --frames 0" + out);
  EXPECT_EQ(text.status, 2);
  EXPECT_CONTAINS(text.out, "--caption: expected printable ASCII");
  // --caption takes one line each time: the scene after it stays the positional argument.
  const CliResult two =
      run("render --caption one --caption two " + scene + " --size 64x36 --frames 0" + out);
  EXPECT_EQ(two.status, 0) << two.out;
}

// ---- the frame cache --------------------------------------------------------------------------

// simulate --cache records the overlay flags; render --from-cache draws the same frame as a
// render with them, and its own overlay flags win over the recorded ones.
TEST(OverlayCache, RenderFromCacheDrawsTheOverlayTheCacheRecords) {
  const fs::path dir = freshDir("overlay_cache");
  const fs::path scene = writeScene(dir, "lanes.toml", kLanesScene);
  const std::string flags =
      "--title 'Cached title' --caption one --caption 'two words' "
      "--overlay-corner top-right";
  const CliResult sim = run("simulate " + scene.string() + " --duration 0.5 -q --cache " +
                            (dir / "cache").string() + " " + flags);
  ASSERT_EQ(sim.status, 0) << sim.out;
  const std::string manifest = readFile(dir / "cache" / "manifest");
  EXPECT_NE(manifest.find("overlay_flag --title Cached title\n"), std::string::npos) << manifest;
  EXPECT_NE(manifest.find("overlay_flag --caption two words\n"), std::string::npos) << manifest;
  EXPECT_NE(manifest.find("overlay_flag --overlay-corner top-right\n"), std::string::npos);

  const CliResult fromCache = run("render --from-cache " + (dir / "cache").string() +
                                  " --frames 9 --no-video -q -o " + (dir / "cached").string());
  ASSERT_EQ(fromCache.status, 0) << fromCache.out;
  const Image cached = readPng((dir / "cached" / "frame_00009.png").string());
  const Image direct = renderFrame(scene, dir / "direct", "--duration 0.5 " + flags, 9);
  EXPECT_EQ(cached.rgba, direct.rgba);
  const Image plain = renderFrame(scene, dir / "plain", "--duration 0.5", 9);
  EXPECT_NE(cached.rgba, plain.rgba) << "the recorded title was not drawn";

  const CliResult off = run("render --from-cache " + (dir / "cache").string() +
                            " --frames 9 --no-video -q --no-overlay -o " + (dir / "off").string());
  ASSERT_EQ(off.status, 0) << off.out;
  const Image none = renderFrame(scene, dir / "none", "--duration 0.5 --no-overlay", 9);
  EXPECT_EQ(readPng((dir / "off" / "frame_00009.png").string()).rgba, none.rgba);
}
