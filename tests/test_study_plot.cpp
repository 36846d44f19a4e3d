// test_study_plot.cpp — the work-precision plots of `partsim study` and the integrator styles
// they share with `partsim compare`: every registered integrator has its own colour and
// marker, drawn the same in a plot and in a compare tile's label; the slope guides' pixels
// fall at the stated order on the log–log axes; an unstable run's cross is in its
// integrator's colour; each point has its dt written beside it; timings are the median, min
// and max of the repeated runs. The plot tests need gnuplot (skipped without it).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "app/study_plot.h"
#include "app/timing_stats.h"
#include "io/compare_tiles.h"
#include "io/integrator_style.h"
#include "io/png.h"
#include "solvers/integrator.h"
#include "test_helpers.h"

namespace {

using namespace partsim;
namespace fs = std::filesystem;
using Rgb = std::array<std::uint8_t, 3>;

bool haveGnuplot() { return findGnuplot(); }

double colorDistance(const std::uint8_t* p, const Rgb& c) {
  return std::hypot(p[0] - c[0], p[1] - c[1], p[2] - c[2]);
}

// Pixels within `tol` of `c` in the box of half-size `half` around (x, y).
int countNear(const Image& img, double x, double y, int half, const Rgb& c, double tol = 40) {
  int n = 0;
  const int cx = static_cast<int>(std::lround(x)), cy = static_cast<int>(std::lround(y));
  for (int py = std::max(0, cy - half); py <= std::min(img.height - 1, cy + half); ++py)
    for (int px = std::max(0, cx - half); px <= std::min(img.width - 1, cx + half); ++px)
      n += colorDistance(img.pixel(px, py), c) <= tol;
  return n;
}

Image draw(const WorkPrecisionPlot& plot, const std::string& name) {
  const fs::path dir = testutil::freshDir("study_plot_" + std::to_string(::getpid()));
  const fs::path png = dir / (name + ".png");
  EXPECT_TRUE(drawWorkPrecisionPlot(plot, png));
  return readPng(png.string());
}

WorkPrecisionPoint point(double seconds, double error, double evals, std::string label = "",
                         bool stable = true) {
  WorkPrecisionPoint p;
  p.seconds = p.secondsMin = p.secondsMax = seconds;
  p.error = error;
  p.evals = evals;
  p.stable = stable;
  p.label = std::move(label);
  return p;
}

// ---- the style table ---------------------------------------------------------------------

TEST(IntegratorStyle, EveryRegisteredIntegratorHasItsOwnColourAndMarker) {
  const auto& names = integratorNames();
  ASSERT_EQ(integratorStyles().size(), names.size());  // no entry for a name not registered
  std::set<Rgb> colours;
  std::set<Marker> markers;
  for (const auto& name : names) {
    const auto& table = integratorStyles();
    const auto it = std::find_if(table.begin(), table.end(),
                                 [&](const IntegratorStyle& s) { return s.name == name; });
    ASSERT_NE(it, table.end()) << name << " has no entry in integratorStyles()";
    colours.insert(it->rgb);
    markers.insert(it->marker);
    for (const auto& other : table) {  // colours far enough apart to tell from each other
      if (other.name != it->name) {
        EXPECT_GT(colorDistance(other.rgb.data(), it->rgb), 60) << name << " vs " << other.name;
      }
    }
  }
  EXPECT_EQ(colours.size(), names.size());
  EXPECT_EQ(markers.size(), names.size());
}

// The same colour reaches both pictures: a plot's point and a compare tile's marker.
TEST(IntegratorStyle, APlotPointAndACompareMarkerHaveTheIntegratorsColour) {
  const auto& names = integratorNames();
  WorkPrecisionPlot plot;
  plot.slopeGuides = plot.pointLabels = false;
  for (std::size_t i = 0; i < names.size(); ++i)  // one point each, a decade apart in cost
    plot.series.push_back(
        {names[i], {point(std::pow(10.0, -5.0 + 0.5 * static_cast<double>(i)), 1e-3, 100)}});
  for (std::size_t i = 0; i < names.size(); ++i)
    plot.series[i].points[0].evals = std::pow(10.0, 2.0 + 0.5 * static_cast<double>(i));
  const WorkPrecisionLayout l = workPrecisionLayout(plot);
  if (haveGnuplot()) {
    const Image img = draw(plot, "styles");
    for (const auto& s : plot.series) {
      const Rgb rgb = integratorStyle(s.name).rgb;
      const auto [x, y] = l.time.pixel(s.points[0].seconds, 1e-3);
      EXPECT_GE(countNear(img, x, y, 6, rgb), 8) << s.name << " in the time panel";
      const auto [ex, ey] = l.evals.pixel(s.points[0].evals, 1e-3);
      EXPECT_GE(countNear(img, ex, ey, 6, rgb), 8) << s.name << " in the evaluations panel";
    }
  }
  for (const auto& name : names) {
    Image tile(240, 160);
    std::fill(tile.rgba.begin(), tile.rgba.end(), std::uint8_t{128});
    const TileLabel label{name + "  dt 10 ms", "cost", "err", "balance", name};
    drawTileLabel(tile, {0, 0, 240, 160}, label);
    const LabelLayout lay = labelLayout(240, 160, label.title);
    EXPECT_GE(countNear(tile, lay.markerX(label.title), lay.markerY(), lay.markerR(),
                        integratorStyle(name).rgb, 0),
              6)
        << name << "'s marker in a compare label";
  }
}

// ---- slope guides ------------------------------------------------------------------------

// The data point (log10 x, log10 y) of pixel (px, py)'s centre: PlotPanel::pixel inverted.
std::pair<double, double> dataAt(const PlotPanel& p, int px, int py) {
  const double u = (px + 0.5 - p.area.x) / p.area.w,
               v = (p.area.y + p.area.h - py - 0.5) / p.area.h;
  return {std::log10(p.x0) + u * (std::log10(p.x1) - std::log10(p.x0)),
          std::log10(p.y0) + v * (std::log10(p.y1) - std::log10(p.y0))};
}

TEST(StudyPlot, SlopeGuidesFallAtOrdersOneTwoAndFourOnTheLogLogAxes) {
  if (!haveGnuplot()) GTEST_SKIP() << "gnuplot is not installed";
  WorkPrecisionPlot plot;
  plot.pointLabels = false;
  // Two lone points: the guides start at the cheaper one's cost and the larger error.
  plot.series = {{"rk4", {point(1e-4, 1e-6, 1e2)}}, {"euler", {point(1e-3, 1e-2, 1e3)}}};
  const WorkPrecisionLayout l = workPrecisionLayout(plot);
  ASSERT_EQ(l.timeGuides.size(), 3u);
  const Image img = draw(plot, "guides");
  const PlotPanel& p = l.time;
  // Every guide-grey pixel between 0.3 and 1.1 decades right of the guides' common start
  // (clear of the start, where they meet, and of their "order p" labels), grouped into the
  // three guides by its direction from the start, then a least-squares line through each
  // group's pixels in log-log: its slope is what a reader measures with a ruler.
  const double lx0 = std::log10(l.timeGuides[0].x0), ly0 = std::log10(l.timeGuides[0].y0);
  struct Px {
    double lx, ly, dir;
  };
  std::vector<Px> grey;
  for (int y = p.area.y + 1; y < p.area.y + p.area.h - 1; ++y)
    for (int x = p.area.x + 1; x < p.area.x + p.area.w - 1; ++x) {
      if (colorDistance(img.pixel(x, y), kSlopeGuideColor) > 45) continue;
      const auto [lx, ly] = dataAt(p, x, y);
      if (lx - lx0 < 0.3 || lx - lx0 > 1.1) continue;
      grey.push_back({lx, ly, (ly - ly0) / (lx - lx0)});
    }
  std::sort(grey.begin(), grey.end(), [](const Px& a, const Px& b) { return a.dir > b.dir; });
  std::vector<std::vector<Px>> groups;  // split where the direction jumps
  for (const Px& q : grey) {
    if (groups.empty() || groups.back().back().dir - q.dir > 0.3) groups.emplace_back();
    groups.back().push_back(q);
  }
  ASSERT_EQ(groups.size(), 3u) << "three dashed guides";
  const int orders[3] = {1, 2, 4};
  for (int g = 0; g < 3; ++g) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const auto n = static_cast<double>(groups[g].size());
    for (const Px& q : groups[g]) {
      sx += q.lx, sy += q.ly, sxx += q.lx * q.lx, sxy += q.lx * q.ly;
    }
    const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    EXPECT_GT(n, 40) << "the order " << orders[g] << " guide's pixels";
    EXPECT_NEAR(slope, -orders[g], 0.05 * orders[g]) << "the order " << orders[g] << " guide";
  }
}

// ---- unstable runs -----------------------------------------------------------------------

TEST(StudyPlot, AnUnstableRunIsACrossInItsIntegratorsColourAlongTheTop) {
  if (!haveGnuplot()) GTEST_SKIP() << "gnuplot is not installed";
  WorkPrecisionPlot plot;
  plot.pointLabels = plot.slopeGuides = false;
  plot.series = {{"rk4", {point(1e-4, 1e-3, 1e2), point(1e-3, 0, 3e3, "", false)}}};
  const WorkPrecisionLayout l = workPrecisionLayout(plot);
  EXPECT_GT(l.unstableY, 1e-3);  // above every stable error
  EXPECT_LT(l.unstableY, l.time.y1);
  const Image img = draw(plot, "unstable");
  const Rgb rk4 = integratorStyle("rk4").rgb;
  for (const auto& [panel, x] : {std::pair{&l.time, 1e-3}, std::pair{&l.evals, 3e3}}) {
    const auto [px, py] = panel->pixel(x, l.unstableY);
    EXPECT_GE(countNear(img, px, py, 8, rk4), 12) << "the cross in rk4's colour";
    EXPECT_LE(countNear(img, px, py, 8, {0, 0, 0}, 60), 2) << "not in black";
  }
}

// ---- dt labels ---------------------------------------------------------------------------

TEST(StudyPlot, EachPointHasItsDtWrittenBesideIt) {
  if (!haveGnuplot()) GTEST_SKIP() << "gnuplot is not installed";
  WorkPrecisionPlot plot;
  plot.slopeGuides = false;
  plot.series = {{"verlet",
                  {point(1e-5, 1e-2, 1e2, "0.04"), point(1e-4, 1e-4, 1e3, "0.02"),
                   point(1e-3, 1e-6, 1e4, "0.01")}}};
  const Image with = draw(plot, "labels");
  plot.pointLabels = false;
  const Image without = draw(plot, "nolabels");
  ASSERT_EQ(with.width, without.width);
  const WorkPrecisionLayout l = workPrecisionLayout(plot);
  for (const auto& pt : plot.series[0].points)
    for (const auto& [panel, x] : {std::pair{&l.time, pt.seconds}, std::pair{&l.evals, pt.evals}}) {
      const auto [px, py] = panel->pixel(x, pt.error);
      int changed = 0;  // a box up and to the right of the point, clear of its marker
      for (int y = static_cast<int>(py) - 22; y < static_cast<int>(py) - 3; ++y)
        for (int xx = static_cast<int>(px) + 5; xx < static_cast<int>(px) + 45; ++xx)
          changed +=
              colorDistance(with.pixel(xx, y), {without.pixel(xx, y)[0], without.pixel(xx, y)[1],
                                                without.pixel(xx, y)[2]}) > 30;
      EXPECT_GE(changed, 15) << "no label beside the point dt = " << pt.label;
    }
}

// ---- timings -----------------------------------------------------------------------------

TEST(TimingStats, MedianMinAndMaxOfTheRepeatedRuns) {
  std::vector<double> source = {3.0, 1.0, 4.0, 1.5, 9.0};  // a synthetic timing source
  std::size_t calls = 0;
  const TimingStats t = timeRepeated(kMinTimedRuns, [&] { return source[calls++]; });
  EXPECT_EQ(calls, 5u);
  EXPECT_EQ(t.runs, 5);
  EXPECT_DOUBLE_EQ(t.median, 3.0);  // sorted 1, 1.5, 3, 4, 9
  EXPECT_DOUBLE_EQ(t.min, 1.0);
  EXPECT_DOUBLE_EQ(t.max, 9.0);
  const TimingStats even = timingStats({4.0, 1.0, 3.0, 2.0, 10.0, 0.5});
  EXPECT_DOUBLE_EQ(even.median, 2.5);  // the mean of the middle two of 0.5 1 2 3 4 10
  EXPECT_DOUBLE_EQ(even.min, 0.5);
  EXPECT_DOUBLE_EQ(even.max, 10.0);
  EXPECT_GE(kMinTimedRuns, 5);
  EXPECT_EQ(timingStats({}).runs, 0);
}

}  // namespace
