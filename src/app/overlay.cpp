#include "app/overlay.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <glm/glm.hpp>
#include <limits>

#include "render/camera.h"
#include "scene/world_builder.h"

namespace partsim {

namespace {

using Vec3 = std::array<double, 3>;

const Rgb8 kWhite{245, 245, 245}, kGrey{205, 205, 205};

std::string format(const char* fmt, double v) {
  char b[64];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

// "t = 1.50 s" (hundredths: frame steps of 1/30 s stay distinct enough to read).
std::string timeText(double t) { return "t = " + format("%.2f", t) + " s"; }

// The integrator line: "rk4, dt = 0.001 s"; dopri5 chooses its steps: its tolerance. Lanes
// with labels name their integrator there, so the line gives the step only.
std::string solverText(const SceneSpec& s, bool laneLabels) {
  if (s.compareIntegrators.empty() && s.integrator == "dopri5")
    return "dopri5, tolerance " + format("%g", s.tolerance);
  const std::string dt = "dt = " + format("%.4g", s.dt) + " s";
  if (s.compareIntegrators.empty()) return s.integrator + ", " + dt;
  if (laneLabels) return dt + " (every lane)";
  std::string names;
  for (const auto& n : s.compareIntegrators) names += (names.empty() ? "" : " | ") + n;
  return names + ", " + dt;
}

// The first ramp coloured by a quantity ("speed", "age"): blocks first, then emitters.
const ColoringSpec* quantityColoring(const SceneSpec& s) {
  auto isQuantity = [](const ColoringSpec& c) { return c.by == "speed" || c.by == "age"; };
  for (const auto& b : s.blocks)
    if (isQuantity(b.coloring)) return &b.coloring;
  for (const auto& e : s.emitters)
    if (isQuantity(e.coloring)) return &e.coloring;
  return nullptr;
}

ColorBarSpec colorBarOf(const ColoringSpec& c) {
  if (c.by == "speed")
    return {"speed (m/s)", format("%g", c.speedLo), format("%g", c.speedHi), c.colors};
  return {"age / lifetime", "0", "1", c.colors};  // age is mapped as age / lifetime
}

void grow(Vec3& lo, Vec3& hi, const Vec3& p, double r = 0.0) {
  for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k] - r), hi[k] = std::max(hi[k], p[k] + r);
}

// Where the pixel (x, y) of world point p is (row 0 at the top); false behind the eye.
bool project(const Camera& cam, const Vec3& p, double& x, double& y) {
  const glm::vec4 clip =
      cam.projection * cam.view *
      glm::vec4(static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2]), 1.0f);
  if (clip.w <= 1e-6f) return false;
  x = (static_cast<double>(clip.x / clip.w) + 1.0) * 0.5 * cam.width;
  y = (1.0 - static_cast<double>(clip.y / clip.w)) * 0.5 * cam.height;
  return std::isfinite(x) && std::isfinite(y);
}

// `size` moved to the corner named `corner`, `margin` from the edges.
Rect atCorner(Rect size, const std::string& corner, int width, int height, int margin) {
  const bool right = corner.find("right") != std::string::npos;
  const bool bottom = corner.rfind("bottom", 0) == 0;
  size.x = right ? width - margin - size.w : margin;
  size.y = bottom ? height - margin - size.h : margin;
  return size;
}

}  // namespace

void laneAnchor(const SceneSpec& s, Vec3& lo, Vec3& hi) {
  if (s.overlay.laneLabelAt) {
    lo = hi = *s.overlay.laneLabelAt;
    return;
  }
  const double inf = std::numeric_limits<double>::infinity();
  lo = {inf, inf, inf}, hi = {-inf, -inf, -inf};
  for (const auto& p : s.particles) grow(lo, hi, {p.x[0], p.x[1], p.x[2]}, p.radius);
  for (const auto& b : s.blocks) {
    if (b.shape == "box") {
      grow(lo, hi, b.min, b.radius), grow(lo, hi, b.max, b.radius);
    } else {
      grow(lo, hi, b.center, b.outerRadius + b.thickness + b.radius);
    }
  }
  for (const auto& c : s.cloths) {
    const ClothParams& p = c.params;
    for (const double su : {0.0, 1.0})
      for (const double sv : {0.0, 1.0})
        grow(lo, hi,
             {p.origin[0] + su * p.u[0] + sv * p.v[0], p.origin[1] + su * p.u[1] + sv * p.v[1],
              p.origin[2] + su * p.u[2] + sv * p.v[2]});
  }
  for (const auto& e : s.emitters) grow(lo, hi, e.params.position);
  if (!(lo[0] <= hi[0])) lo = hi = {0.0, static_cast<double>(s.render.groundHeight), 0.0};
  hi[1] = lo[1];  // the bottom face: labels go under it
}

std::unique_ptr<FrameOverlay> FrameOverlay::make(const SceneSpec& spec) {
  const OverlaySpec& o = spec.overlay;
  const bool lanes = o.laneLabels && spec.compareIntegrators.size() > 1;
  const bool bar = o.colorBar && quantityColoring(spec) != nullptr;
  if (!o.box && !lanes && !bar) return nullptr;
  return std::make_unique<FrameOverlay>(spec);
}

FrameOverlay::FrameOverlay(const SceneSpec& spec)
    : spec_(spec.overlay),
      camera_(spec.camera),
      fps_(spec.fps),
      prerollFrames_(spec.prerollFrames()),
      duration_(spec.duration) {
  const std::size_t n = spec.compareIntegrators.size();
  if (spec_.laneLabels && n > 1) {
    laneNames_ = spec.compareIntegrators;
    Vec3 lo, hi;
    laneAnchor(spec, lo, hi);
    for (std::size_t k = 0; k < n; ++k) {
      const auto shift = laneOffset(spec, k, n);
      Vec3 a = lo, b = hi;
      for (int c = 0; c < 3; ++c) a[c] += shift[c], b[c] += shift[c];
      laneLo_.push_back(a), laneHi_.push_back(b);
    }
  }
  solverLine_ = solverText(spec, !laneNames_.empty());
  if (const ColoringSpec* c = quantityColoring(spec); c && spec_.colorBar) {
    colorBar_ = true;
    bar_ = colorBarOf(*c);
  }
}

void FrameOverlay::noteCamera(int index, const CameraSpec& camera) {
  noted_[static_cast<std::size_t>(index) % 2] = {index, camera};
}

const CameraSpec& FrameOverlay::cameraOf(int index) const {
  const Noted& n = noted_[static_cast<std::size_t>(index) % 2];
  return n.index == index ? n.camera : camera_;
}

std::vector<OverlayLine> FrameOverlay::boxLines(int index, const OverlayMetrics& m) const {
  std::vector<OverlayLine> lines;
  if (!spec_.title.empty()) lines.push_back({spec_.title, m.titleScale, kWhite});
  if (spec_.time)  // the simulated time, as SceneSpec::frameTime gives it
    lines.push_back({timeText(static_cast<double>(index + prerollFrames_) / fps_), m.scale, kGrey});
  if (spec_.solver) lines.push_back({solverLine_, m.scale, kGrey});
  for (const auto& c : spec_.captions) lines.push_back({c, m.scale, kWhite});
  return lines;
}

void FrameOverlay::drawLaneLabels(Image& img, const CameraSpec& cameraSpec) const {
  const OverlayMetrics m = OverlayMetrics::forHeight(img.height);
  const Camera cam = makeCamera(cameraSpec, img.width, img.height);
  for (std::size_t k = 0; k < laneNames_.size(); ++k) {
    double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, yBottom = -x0;
    bool seen = false;
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 p{(corner & 1) ? laneHi_[k][0] : laneLo_[k][0],
                   (corner & 2) ? laneHi_[k][1] : laneLo_[k][1],
                   (corner & 4) ? laneHi_[k][2] : laneLo_[k][2]};
      double x = 0, y = 0;
      if (!project(cam, p, x, y)) continue;
      seen = true;
      x0 = std::min(x0, x), x1 = std::max(x1, x), yBottom = std::max(yBottom, y);
    }
    const double cx = 0.5 * (x0 + x1), top = yBottom + m.pad;
    if (!seen || cx < 0.0 || cx >= img.width) continue;  // behind the camera or beside the frame
    const std::vector<OverlayLine> line{{laneNames_[k], m.titleScale, kWhite}};
    Rect r = textBoxSize(line, m);
    r.x = std::clamp(static_cast<int>(std::lround(cx)) - r.w / 2, m.margin,
                     std::max(m.margin, img.width - m.margin - r.w));
    r.y = std::clamp(static_cast<int>(std::lround(top)), m.margin,
                     std::max(m.margin, img.height - m.margin - r.h));
    drawTextBox(img, r, line, m);
    placed_.lanes[k] = r;
  }
}

void FrameOverlay::draw(Image& img, int index) const {
  placed_ = {};
  placed_.lanes.assign(laneNames_.size(), Rect{});
  const OverlayMetrics m = OverlayMetrics::forHeight(img.height);
  if (!laneNames_.empty()) drawLaneLabels(img, cameraOf(index));
  if (colorBar_) {
    const std::string corner =
        spec_.box && spec_.corner == "bottom-right" ? "bottom-left" : "bottom-right";
    placed_.colorBar =
        atCorner(colorBarSize(bar_, m, img.width), corner, img.width, img.height, m.margin);
    drawColorBar(img, placed_.colorBar, bar_, m);
  }
  if (!spec_.box) return;
  const std::vector<OverlayLine> lines = boxLines(index, m);
  if (lines.empty()) return;
  // The width of the longest time text, so that the box does not change size as t grows.
  const double last = duration_ + static_cast<double>(prerollFrames_) / fps_;
  const int timeWidth = spec_.time ? textWidth(timeText(last)) * m.scale : 0;
  placed_.box =
      atCorner(textBoxSize(lines, m, timeWidth), spec_.corner, img.width, img.height, m.margin);
  drawTextBox(img, placed_.box, lines, m);
}

}  // namespace partsim
