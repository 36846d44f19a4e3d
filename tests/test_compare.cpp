// test_compare.cpp — `partsim compare` by running the binary on tiny scenes (a few frames at
// a few hundred pixels): each tile is exactly a plain `partsim render` of the scene at tile
// size outside its label box, the video has the requested size and round(D·F)+1 frames, an
// unstable integrator freezes (greyed, bannered) while the others move and the run exits 0,
// the reported orbit errors equal distances computed here from `simulate --trace` runs,
// labels contain text, two runs agree outside the cost line, and bad input exits 2 leaving
// nothing. Also the grid layout and the position error on their own.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <sstream>

#include "io/compare_tiles.h"
#include "io/png.h"
#include "io/video_sink.h"
#include "sim/position_error.h"
#include "test_helpers.h"

using namespace partsim;
using namespace testutil;
namespace fs = std::filesystem;

namespace {

// 160x120 (aspect 4:3): a pinned red ball, a ball falling under gravity onto the ground and a
// pair of particles on a spring (so tiles differ by integrator). 20 fps, dt = 0.01.
const char* kScene = R"(
[scene]
name = "cmp"
duration = 0.3
fps = 20
[solver]
integrator = "rk4"
dt = 0.01
[camera]
eye = [0.0, 1.0, 4.0]
target = [0.0, 1.0, 0.0]
fov = 45.0
[render]
width = 160
height = 120
background = [0.0, 0.0, 0.0]
trails = 5
[[particle]]
position = [0.0, 1.0, 0.0]
radius = 0.12
color = [1.0, 0.0, 0.0]
pinned = true
[[particle]]
position = [-0.8, 1.5, 0.0]
velocity = [0.5, 0.0, 0.0]
radius = 0.1
color = [0.0, 0.0, 1.0]
[[particle]]
position = [0.6, 1.5, 0.0]
velocity = [0.0, 2.0, 0.0]
radius = 0.08
color = [0.0, 1.0, 0.0]
[[particle]]
position = [1.0, 1.5, 0.0]
radius = 0.08
color = [1.0, 1.0, 0.0]
[[spring]]
a = 2
b = 3
ks = 50.0
kd = 0.1
rest = 0.3
[[force]]
type = "gravity"
)";

// The orbit of scenes/orbit-compare.toml without its [compare] lanes: r = 0.8 m, k M = 6.35.
const char* kOrbit = R"(
[scene]
name = "orbit"
duration = 1.0
fps = 10
[solver]
integrator = "verlet"
dt = 0.01
[camera]
eye = [0.0, 4.2, 4.6]
target = [0.0, 0.5, 0.0]
[render]
width = 160
height = 90
[[particle]]
position = [0.0, 0.6, 0.0]
mass = 6.35
radius = 0.12
pinned = true
[[particle]]
position = [0.8, 0.6, 0.0]
velocity = [0.0, 0.0, -2.817356917396161]
mass = 0.001
radius = 0.05
[[force]]
type = "attraction"
k = 1.0
)";

// Stiff: ks·h²/m = 1e4 · 1e-4 / 0.01 = 100 — explicit Euler explodes within a few steps,
// implicit Euler does not. A free ball falls beside it so every tile has something moving.
const char* kStiff = R"(
[scene]
name = "stiff"
duration = 0.5
fps = 10
[solver]
integrator = "implicit-euler"
dt = 0.01
[camera]
eye = [0.0, 1.0, 4.0]
target = [0.0, 1.0, 0.0]
[render]
width = 160
height = 120
[[particle]]
position = [0.0, 1.5, 0.0]
mass = 0.01
radius = 0.1
pinned = true
[[particle]]
position = [0.35, 1.5, 0.0]
mass = 0.01
radius = 0.1
color = [0.2, 0.9, 0.3]
[[particle]]
position = [-0.8, 1.8, 0.0]
mass = 0.05
radius = 0.15
color = [0.3, 0.4, 1.0]
[[spring]]
a = 0
b = 1
ks = 10000.0
kd = 0.0
rest = 0.3
[[force]]
type = "gravity"
)";

Image frameAt(const fs::path& dir, int k) { return readPng((dir / frameName(k)).string()); }

int countFrames(const fs::path& dir) {
  int n = 0;
  while (fs::exists(dir / frameName(n))) ++n;
  return n;
}

bool samePixel(const std::uint8_t* a, const std::uint8_t* b) {
  return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

// Pixels of tile `at` in `composite` that differ from `plain` (tile-sized), outside `skip`
// (tile coordinates).
int tileDifferences(const Image& composite, const Rect& at, const Image& plain, const Rect& skip) {
  int n = 0;
  for (int y = 0; y < at.h; ++y)
    for (int x = 0; x < at.w; ++x)
      if (!skip.contains(x, y) &&
          !samePixel(composite.pixel(at.x + x, at.y + y), plain.pixel(x, y)))
        ++n;
  return n;
}

// compare.csv as rows of column -> value.
std::vector<std::map<std::string, std::string>> readCsv(const fs::path& path) {
  std::istringstream in(readFile(path));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) header.push_back(c);
  }
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string c;
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (!std::getline(ss, c, ',')) c.clear();
      row[header[i]] = c;
    }
    rows.push_back(row);
  }
  return rows;
}

// Trace rows of one particle id: t -> position.
std::map<double, std::array<double, 3>> traceOf(const fs::path& path, int id) {
  std::map<double, std::array<double, 3>> out;
  std::istringstream in(readFile(path));
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    double t, x, y, z, vx, vy, vz;
    int i;
    if (std::sscanf(line.c_str(), "%lf,%d,%lf,%lf,%lf,%lf,%lf,%lf", &t, &i, &x, &y, &z, &vx, &vy,
                    &vz) == 8 &&
        i == id)
      out[t] = {x, y, z};
  }
  return out;
}

std::string lineStartingWith(const std::string& text, const std::string& prefix) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(prefix, 0) == 0) return line;
  return {};
}

}  // namespace

TEST(CompareLayout, GridsForCommonCountsFitTheFrameWithoutOverlap) {
  struct Case {
    int n, cols, rows, tileW, tileH;
  };
  // 1280x720, aspect 16:9: tile widths (1280 - (cols-1)·2)/cols, heights likewise.
  for (const Case c : {Case{1, 1, 1, 1280, 720}, Case{2, 2, 1, 639, 720}, Case{3, 2, 2, 639, 359},
                       Case{4, 2, 2, 639, 359}, Case{6, 3, 2, 425, 359}, Case{8, 3, 3, 425, 238}}) {
    const TileGrid g = layoutTiles(1280, 720, c.n, 16.0 / 9.0);
    EXPECT_EQ(g.cols, c.cols) << c.n;
    EXPECT_EQ(g.rows, c.rows) << c.n;
    EXPECT_EQ(g.tileW, c.tileW) << c.n;
    EXPECT_EQ(g.tileH, c.tileH) << c.n;
    for (int i = 0; i < g.cells(); ++i) {
      const Rect a = g.tile(i);
      EXPECT_GE(a.x, 0);
      EXPECT_GE(a.y, 0);
      EXPECT_LE(a.x + a.w, 1280);
      EXPECT_LE(a.y + a.h, 720);
      for (int j = 0; j < i; ++j) {
        const Rect b = g.tile(j);
        const bool apart =
            a.x >= b.x + b.w || b.x >= a.x + a.w || a.y >= b.y + b.h || b.y >= a.y + a.h;
        EXPECT_TRUE(apart) << c.n << ": tiles " << i << " and " << j << " overlap";
      }
    }
  }
}

TEST(CompareLayout, LabelBoxDependsOnSizeAndTitleOnlyAndFitsTheTile) {
  const LabelLayout a = labelLayout(426, 359, "rk4  dt 16.67 ms");
  EXPECT_EQ(a.scale, 2);  // readable at 1280x720: caps 14 px tall
  EXPECT_LE(a.box.x + a.box.w, 426);
  EXPECT_LE(a.box.y + a.box.h, 359);
  for (int i = 0; i < kLabelLines; ++i) {  // each line's glyphs (9 font units) inside the box
    EXPECT_GE(a.line(i).y, a.box.y);
    EXPECT_LE(a.line(i).y + 9 * a.scale, a.box.y + a.box.h);
  }
  const LabelLayout small = labelLayout(105, 89, "symplectic-euler  dt 1.961 ms");
  EXPECT_EQ(small.scale, 1);
  EXPECT_LE(small.box.x + small.box.w, 105);
}

TEST(CompareOverlay, LabelDrawsEachLineInsideItsBoxAndNothingOutside) {
  Image plain(200, 120);
  for (std::size_t i = 0; i < plain.rgba.size(); ++i)
    plain.rgba[i] = static_cast<std::uint8_t>(i % 4 == 3 ? 255 : 100);
  const Rect at{0, 0, 200, 120};
  TileLabel label{"euler  dt 10 ms", "cost 1.00 ms/frame", "err 1.00e-03 m rms",
                  "balance 2.00e-02"};
  Image a = plain, b = plain;
  drawTileLabel(a, at, label);
  label.error = "err 9.99e-01 m rms";
  drawTileLabel(b, at, label);
  const LabelLayout l = labelLayout(200, 120, label.title);
  int outside = 0, errorLine = 0, otherLines = 0;
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 200; ++x) {
      if (!l.box.contains(x, y)) {
        outside += !samePixel(a.pixel(x, y), plain.pixel(x, y));
        continue;
      }
      const bool differ = !samePixel(a.pixel(x, y), b.pixel(x, y));
      (l.line(2).contains(x, y) ? errorLine : otherLines) += differ;
    }
  EXPECT_EQ(outside, 0);
  EXPECT_GT(errorLine, 10);  // the changed value shows, in its line only
  EXPECT_EQ(otherLines, 0);
}

TEST(ComparePositionError, RmsAndMaxOverFreeParticlesMatchedById) {
  ParticleSystem run, ref;
  ParticleInit p;
  for (int i = 0; i < 4; ++i) {
    p.pinned = i == 0;
    p.x[0] = i;
    run.add(p);
    ref.add(p);
  }
  run.x[3 * 0 + 1] += 5.0;  // pinned: not counted
  run.x[3 * 1 + 1] += 3.0;
  run.x[3 * 2 + 2] += 4.0;
  // id 3 is missing from the reference (e.g. it died there): not counted.
  ref.removeIf({0, 0, 0, 1});
  run.x[3 * 3] += 100.0;
  const PositionError e = positionError(run, ref);
  EXPECT_EQ(e.matched, 2u);
  EXPECT_DOUBLE_EQ(e.rms, std::sqrt((9.0 + 16.0) / 2.0));
  EXPECT_DOUBLE_EQ(e.max, 4.0);
}

TEST(CompareCli, EachTileIsAPlainRenderAtTileSizeOutsideItsLabelAndTheLabelHasText) {
  const fs::path dir = freshDir("compare_tiles");
  const std::string scene = writeFile(dir / "cmp.toml", kScene);
  const CliResult r = run("compare " + scene + " --integrators euler,verlet --size 322x122 -o " +
                          (dir / "cmp").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.out;
  const TileGrid grid = layoutTiles(322, 122, 2, 160.0 / 120.0);
  ASSERT_EQ(grid.tileW, 160);
  ASSERT_EQ(grid.tileH, 122);
  const char* names[] = {"euler", "verlet"};
  for (int i = 0; i < 2; ++i) {
    const fs::path plain = dir / names[i];
    const CliResult p = run("render " + scene + " --size 160x122 --no-video --integrator " +
                            names[i] + " -o " + plain.string() + " --quiet");
    ASSERT_EQ(p.status, 0) << p.out;
    const LabelLayout l = labelLayout(160, 122, std::string(names[i]) + "  dt 10 ms");
    const Rect at = grid.tile(i);
    for (int k = 0; k < 7; ++k) {
      const Image c = frameAt(dir / "cmp", k), ref = frameAt(plain, k);
      EXPECT_EQ(tileDifferences(c, at, ref, l.box), 0) << names[i] << " frame " << k;
      // Inside the box: the title and the error in their colours, which the scene has none of.
      int title = 0, error = 0;
      for (int y = 0; y < l.box.h; ++y)
        for (int x = 0; x < l.box.w; ++x) {
          const std::uint8_t* q = c.pixel(at.x + l.box.x + x, at.y + l.box.y + y);
          const std::uint8_t titleRgb[3] = {245, 245, 245}, errorRgb[3] = {255, 214, 96};
          title += l.line(0).contains(l.box.x + x, l.box.y + y) && samePixel(q, titleRgb);
          error += l.line(2).contains(l.box.x + x, l.box.y + y) && samePixel(q, errorRgb);
        }
      EXPECT_GT(title, 20) << names[i] << " frame " << k;
      EXPECT_GT(error, 20) << names[i] << " frame " << k;
    }
  }
  // The two tiles differ (the integrators do), and the video and the frames have the whole
  // grid's size and round(0.3 · 20) + 1 = 7 frames.
  EXPECT_EQ(countFrames(dir / "cmp"), 7);
  const Image last = frameAt(dir / "cmp", 6);
  EXPECT_EQ(last.width, 322);
  EXPECT_EQ(last.height, 122);
  const VideoInfo v = probeVideo((dir / "cmp" / "cmp-compare.mp4").string());
  EXPECT_EQ(v.width, 322);
  EXPECT_EQ(v.height, 122);
  EXPECT_EQ(v.frames, 7);
  EXPECT_EQ(v.codec, "h264");
  EXPECT_EQ(readCsv(dir / "cmp" / "compare.csv").size(), 14u);
  EXPECT_CONTAINS(r.out, "euler");
  EXPECT_CONTAINS(r.out, "stable");
}

TEST(CompareCli, TwoRunsGiveIdenticalFramesOutsideTheCostLines) {
  const fs::path dir = freshDir("compare_determinism");
  const std::string scene = writeFile(dir / "cmp.toml", kScene);
  for (const char* out : {"a", "b"}) {
    const CliResult r = run("compare " + scene + " --integrators rk4,symplectic-euler,midpoint " +
                            "--size 240x180 --duration 0.2 -o " + (dir / out).string() + " -q");
    ASSERT_EQ(r.status, 0) << r.out;
  }
  const TileGrid grid = layoutTiles(240, 180, 3, 160.0 / 120.0);
  std::vector<Rect> cost;
  const char* names[] = {"rk4", "symplectic-euler", "midpoint"};
  for (int i = 0; i < 3; ++i) {
    const Rect at = grid.tile(i);
    const Rect line = labelLayout(at.w, at.h, std::string(names[i]) + "  dt 10 ms").line(kCostLine);
    cost.push_back({at.x + line.x, at.y + line.y, line.w, line.h});
  }
  ASSERT_EQ(countFrames(dir / "a"), 5);
  for (int k = 0; k < 5; ++k) {
    const Image a = frameAt(dir / "a", k), b = frameAt(dir / "b", k);
    int differ = 0;
    for (int y = 0; y < 180; ++y)
      for (int x = 0; x < 240; ++x) {
        const bool inCost =
            std::any_of(cost.begin(), cost.end(), [&](const Rect& c) { return c.contains(x, y); });
        differ += !inCost && !samePixel(a.pixel(x, y), b.pixel(x, y));
      }
    EXPECT_EQ(differ, 0) << "frame " << k;
  }
}

TEST(CompareCli, AnUnstableIntegratorFreezesGreyedAndMarkedWhileTheOthersMove) {
  const fs::path dir = freshDir("compare_unstable");
  const std::string scene = writeFile(dir / "stiff.toml", kStiff);
  const CliResult r =
      run("compare " + scene + " --integrators euler,implicit-euler --size 322x122 " + "-o " +
          (dir / "out").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.out;  // the video was written
  EXPECT_CONTAINS(r.out, "UNSTABLE by step");
  EXPECT_CONTAINS(r.out, "unstable: euler");
  const std::string implicitRow = lineStartingWith(r.out, "  implicit-euler ");
  EXPECT_CONTAINS(implicitRow, "stable");
  EXPECT_EQ(implicitRow.find("UNSTABLE"), std::string::npos) << implicitRow;
  ASSERT_EQ(countFrames(dir / "out"), 6);
  EXPECT_EQ(probeVideo((dir / "out" / "stiff-compare.mp4").string()).frames, 6);

  const auto rows = readCsv(dir / "out" / "compare.csv");
  ASSERT_EQ(rows.size(), 12u);
  EXPECT_EQ(rows[0].at("status"), "ok");
  EXPECT_EQ(rows[10].at("integrator"), "euler");
  EXPECT_EQ(rows[10].at("status"), "unstable");
  EXPECT_EQ(rows[11].at("integrator"), "implicit-euler");
  EXPECT_EQ(rows[11].at("status"), "ok");

  const TileGrid grid = layoutTiles(322, 122, 2, 160.0 / 120.0);
  const Rect eu = grid.tile(0), im = grid.tile(1);
  const LabelLayout le = labelLayout(eu.w, eu.h, "euler  dt 10 ms");
  const LabelLayout li = labelLayout(im.w, im.h, "implicit-euler  dt 10 ms");
  const Image f4 = frameAt(dir / "out", 4), f5 = frameAt(dir / "out", 5);
  // Euler: frozen — the last two frames are identical everywhere in its tile, greyed
  // (r = g = b) outside the label and the banner, and the red banner is in the middle.
  int changed = 0, coloured = 0, banner = 0;
  for (int y = 0; y < eu.h; ++y)
    for (int x = 0; x < eu.w; ++x) {
      const std::uint8_t* p = f5.pixel(eu.x + x, eu.y + y);
      changed += !samePixel(p, f4.pixel(eu.x + x, eu.y + y));
      const bool red = p[0] == 255 && p[1] == 96 && p[2] == 80;
      banner += red && std::abs(y - eu.h / 2) < 12;
      coloured += !le.box.contains(x, y) && !red && std::abs(y - eu.h / 2) >= 12 &&
                  !(p[0] == p[1] && p[1] == p[2]);
    }
  EXPECT_EQ(changed, 0);
  EXPECT_EQ(coloured, 0);
  EXPECT_GT(banner, 30);
  // Implicit Euler goes on: its tile changes from frame to frame outside the label (the ball
  // falls), and it is never greyed.
  int moved = 0, colour = 0;
  for (int y = 0; y < im.h; ++y)
    for (int x = 0; x < im.w; ++x) {
      if (li.box.contains(x, y)) continue;
      const std::uint8_t* p = f5.pixel(im.x + x, im.y + y);
      moved += !samePixel(p, f4.pixel(im.x + x, im.y + y));
      colour += !(p[0] == p[1] && p[1] == p[2]);
    }
  EXPECT_GT(moved, 50);
  EXPECT_GT(colour, im.w * im.h / 4);
}

TEST(CompareCli, OrbitErrorsAreDistancesToTheFineRk4RunAndRk4IsFarBelowEuler) {
  const fs::path dir = freshDir("compare_orbit");
  const std::string scene = writeFile(dir / "orbit.toml", kOrbit);
  const CliResult r = run("compare " + scene + " --integrators euler,rk4 --no-png -o " +
                          (dir / "out").string() + " -q");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_FALSE(fs::exists(dir / "out" / "frame_00000.png"));
  const auto rows = readCsv(dir / "out" / "compare.csv");
  ASSERT_EQ(rows.size(), 22u);  // 11 frames × 2 tiles

  // The same runs through an independent path: `simulate --trace`, euler at dt and rk4 at
  // dt/16 (the default reference; dt = 0.01 divides the frame interval), then the distance of
  // the planet (id 1) here. The sun is pinned and does not count.
  char refDt[64];
  std::snprintf(refDt, sizeof refDt, "%.17g", 0.1 / 10 / 16);
  ASSERT_EQ(
      run("simulate " + scene + " --integrator euler -q --trace " + (dir / "euler.csv").string())
          .status,
      0);
  ASSERT_EQ(run("simulate " + scene + " --integrator rk4 --dt " + refDt + " -q --trace " +
                (dir / "ref.csv").string())
                .status,
            0);
  const auto euler = traceOf(dir / "euler.csv", 1), ref = traceOf(dir / "ref.csv", 1);
  ASSERT_EQ(euler.size(), 11u);
  ASSERT_EQ(ref.size(), 11u);
  auto e = euler.begin();
  auto f = ref.begin();
  for (int k = 0; k < 11; ++k, ++e, ++f) {
    const auto& row = rows[2 * k];
    ASSERT_EQ(row.at("integrator"), "euler");
    double d2 = 0;
    for (int c = 0; c < 3; ++c) d2 += (e->second[c] - f->second[c]) * (e->second[c] - f->second[c]);
    EXPECT_NEAR(std::stod(row.at("error_rms")), std::sqrt(d2), 1e-12 + 1e-9 * std::sqrt(d2))
        << "frame " << k;
    EXPECT_EQ(row.at("matched"), "1");
  }
  // The reference is close to the circle r = 0.8, ω = sqrt(kM/r³), it starts on.
  const double w = std::sqrt(6.35 / (0.8 * 0.8 * 0.8));
  const auto& end = ref.rbegin()->second;
  EXPECT_NEAR(end[0], 0.8 * std::cos(w * 1.0), 1e-4);
  EXPECT_NEAR(end[2], -0.8 * std::sin(w * 1.0), 1e-4);
  // Euler (first order) has drifted by centimetres, rk4 (fourth order) by far less.
  const double eEuler = std::stod(rows[20].at("error_rms")),
               eRk4 = std::stod(rows[21].at("error_rms"));
  EXPECT_GT(eEuler, 0.01);
  EXPECT_LT(eRk4, 1e-4 * eEuler);
  // Energy: Euler gains energy on an orbit; rk4 hardly changes it.
  EXPECT_GT(std::stod(rows[20].at("balance")), 100 * std::stod(rows[21].at("balance")));
}

// The words of the summary row of tile `name` ("  euler  0.01 s  ..."), split at blanks.
std::vector<std::string> summaryRow(const std::string& out, const std::string& name) {
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string x; words >> x;) w.push_back(x);
    if (w.size() > 9 && w[0] == name && w[2] == "s") return w;
  }
  return {};
}

TEST(CompareCli, TheHorizonIsTheFirstFrameWhoseErrorPassesTheThreshold) {
  const fs::path dir = freshDir("compare_horizon");
  const std::string scene = writeFile(dir / "orbit.toml", kOrbit);
  const std::string base = "compare " + scene + " --integrators euler,rk4 --no-png -q -o ";
  ASSERT_EQ(run(base + (dir / "a").string()).status, 0);
  const auto rows = readCsv(dir / "a" / "compare.csv");  // frame k: rows 2k (euler), 2k + 1
  ASSERT_EQ(rows.size(), 22u);
  // Euler spirals out: its error grows frame by frame. A threshold a hair below its error at
  // frame 6 puts the horizon there, t = 0.6 s (not at 0.5: the error is over 1 % smaller);
  // rk4 (1e-4 of euler's error) never passes it.
  for (int k = 2; k <= 10; ++k)
    ASSERT_GT(std::stod(rows[2 * k].at("error_rms")), std::stod(rows[2 * k - 2].at("error_rms")));
  ASSERT_GT(std::stod(rows[12].at("error_rms")), 1.01 * std::stod(rows[10].at("error_rms")));
  char threshold[64];
  std::snprintf(threshold, sizeof threshold, "%.17g",
                (1 - 1e-6) * std::stod(rows[12].at("error_rms")));
  const CliResult r = run(base + (dir / "b").string() + " --horizon-error " + threshold);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto euler = summaryRow(r.out, "euler"), rk4 = summaryRow(r.out, "rk4");
  ASSERT_FALSE(euler.empty()) << r.out;
  ASSERT_FALSE(rk4.empty()) << r.out;
  EXPECT_EQ(euler[8], "0.6") << r.out;
  EXPECT_EQ(rk4[8] + " " + rk4[9], "> 1") << r.out;
  EXPECT_CONTAINS(r.out, "ranking    by horizon: rk4, euler; by final err: rk4, euler\n");
  for (const char* bad : {"0", "-1", "nan"}) {
    const CliResult b = run(base + (dir / "c").string() + " --horizon-error " + bad);
    EXPECT_EQ(b.status, 2) << bad;
    EXPECT_CONTAINS(b.out, "--horizon-error");
  }
}

TEST(CompareCli, BadIntegratorListsExitTwoNamingTheValidOnesAndWriteNothing) {
  const fs::path dir = freshDir("compare_bad");
  const std::string scene = writeFile(dir / "cmp.toml", kScene);
  const fs::path out = dir / "out";
  for (const char* list : {"euler,bogus", "euler,,rk4", "rk4,rk4"}) {
    const CliResult r =
        run("compare " + scene + " --integrators " + list + " -o " + out.string() + " -q");
    EXPECT_EQ(r.status, 2) << list << "\n" << r.out;
    EXPECT_CONTAINS(r.out, "--integrators");
    EXPECT_FALSE(fs::exists(out)) << list;
  }
  const CliResult r = run("compare " + scene + " --integrators euler,bogus -o " + out.string());
  EXPECT_CONTAINS(r.out, "\"bogus\"");
  for (const char* name :
       {"euler", "midpoint", "rk4", "symplectic-euler", "verlet", "implicit-euler", "dopri5"})
    EXPECT_CONTAINS(r.out, name);
  // A method a velocity-field scene cannot use, and a bad reference, are the same kind of error.
  const std::string flow = writeFile(dir / "flow.toml", R"(
[scene]
name = "flow"
duration = 0.2
[[field]]
type = "rotation"
[[particle]]
position = [1.0, 0.0, 0.0]
)");
  const CliResult f = run("compare " + flow + " --integrators rk4,verlet -o " + out.string());
  EXPECT_EQ(f.status, 2) << f.out;
  EXPECT_CONTAINS(f.out, "--integrators: \"verlet\"");
  const CliResult g = run("compare " + scene + " --reference nope -o " + out.string());
  EXPECT_EQ(g.status, 2) << g.out;
  EXPECT_CONTAINS(g.out, "--reference: unknown integrator \"nope\"");
  const CliResult h =
      run("compare " + flow + " --integrators rk4 --reference verlet -o " + out.string());
  EXPECT_EQ(h.status, 2) << h.out;
  EXPECT_CONTAINS(h.out, "--reference: \"verlet\"");
  EXPECT_FALSE(fs::exists(out));
}

TEST(CompareCli, TheReferenceCanBeChosenOrLeftOut) {
  const fs::path dir = freshDir("compare_reference");
  const std::string scene = writeFile(dir / "orbit.toml", kOrbit);
  const CliResult none = run("compare " + scene + " --integrators euler --reference-substeps 0 " +
                             "--duration 0.2 --no-png -q -o " + (dir / "none").string());
  ASSERT_EQ(none.status, 0) << none.out;
  EXPECT_CONTAINS(none.out, "reference  none");
  for (const auto& row : readCsv(dir / "none" / "compare.csv")) {
    EXPECT_EQ(row.at("error_rms"), "");
    EXPECT_EQ(row.at("matched"), "0");
  }
  // verlet at dt/4 as the reference: euler's error against it equals the distance between
  // the two traces, computed here.
  const CliResult v =
      run("compare " + scene + " --integrators euler --reference verlet " +
          "--reference-substeps 4 --duration 0.2 --no-png -q -o " + (dir / "v").string());
  ASSERT_EQ(v.status, 0) << v.out;
  EXPECT_CONTAINS(v.out, "reference  verlet at 0.0025 s (dt/4)");
  char refDt[64];
  std::snprintf(refDt, sizeof refDt, "%.17g", 0.1 / 10 / 4);
  ASSERT_EQ(run("simulate " + scene + " --duration 0.2 --integrator euler -q --trace " +
                (dir / "e.csv").string())
                .status,
            0);
  ASSERT_EQ(run("simulate " + scene + " --duration 0.2 --integrator verlet --dt " + refDt +
                " -q --trace " + (dir / "r.csv").string())
                .status,
            0);
  const auto e = traceOf(dir / "e.csv", 1).rbegin()->second;
  const auto r = traceOf(dir / "r.csv", 1).rbegin()->second;
  const double d = std::hypot(e[0] - r[0], e[1] - r[1], e[2] - r[2]);
  const auto rows = readCsv(dir / "v" / "compare.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_NEAR(std::stod(rows.back().at("error_rms")), d, 1e-12 + 1e-9 * d);
}

TEST(CompareCli, EveryShippedSceneComparesWithItsDefaultIntegrators) {
  const fs::path dir = freshDir("compare_scenes");
  int scenes = 0;
  for (const auto& e : fs::directory_iterator(fs::path(PARTSIM_SOURCE_DIR) / "scenes")) {
    if (e.path().extension() != ".toml") continue;
    ++scenes;
    const std::string name = e.path().stem().string();
    const fs::path out = dir / name;
    // Two frames at 20 fps, a coarse reference: this checks that it runs, not the numbers.
    const CliResult r = run("compare " + e.path().string() +
                            " --size 128x72 --fps 20 --duration 0.05 --reference-substeps 2 "
                            "--no-png -q -o " +
                            out.string());
    ASSERT_EQ(r.status, 0) << name << "\n" << r.out;
    const auto rows = readCsv(out / "compare.csv");
    EXPECT_EQ(probeVideo((out / (name + "-compare.mp4")).string()).frames, 2) << name;
    // Velocity-field scenes get the four first-order methods, others six (five with lagrange
    // constraints: not implicit-euler), orbit-compare its [compare] lanes' three.
    const bool lagrange = !parseScene(e.path().string()).constraints.defs.empty();
    const std::size_t tiles = name == "flowfield"       ? 4
                              : name == "orbit-compare" ? 3
                              : lagrange                ? 5
                                                        : 6;
    EXPECT_EQ(rows.size(), 2 * tiles) << name;
  }
  EXPECT_GE(scenes, 7);
}
