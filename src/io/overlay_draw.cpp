#include "io/overlay_draw.h"

#include <algorithm>
#include <cmath>

#include "core/color_ramp.h"

namespace partsim {

namespace {

constexpr int kLineUnits = 9;  // font units of a line: capitals 0..7, descenders to 9
constexpr int kGapUnits = 2;   // between lines

int lineHeight(const OverlayLine& l) { return kLineUnits * l.scale; }

}  // namespace

OverlayMetrics OverlayMetrics::forHeight(int height) {
  OverlayMetrics m;
  m.scale = std::max(1, (15 * height + 6999) / 7000);  // ceil(0.015 H / 7)
  m.titleScale = m.scale + 1;
  m.pad = 3 * m.scale;
  m.margin = std::max(4, height / 50);
  return m;
}

Rect textBoxSize(const std::vector<OverlayLine>& lines, const OverlayMetrics& m, int minTextWidth) {
  int w = minTextWidth, h = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    w = std::max(w, textWidth(lines[i].text) * lines[i].scale);
    h += lineHeight(lines[i]) + (i > 0 ? kGapUnits * lines[i].scale : 0);
  }
  return {0, 0, w + 2 * m.pad, h + 2 * m.pad};
}

void darkenRect(Image& img, const Rect& box) {
  const Rect r = intersect(box, imageRect(img));
  for (int y = r.y; y < r.y + r.h; ++y)
    for (int x = r.x; x < r.x + r.w; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      for (int c = 0; c < 3; ++c) p[c] = static_cast<std::uint8_t>((p[c] * 2 + 2) / 5);
    }
}

void drawTextBox(Image& img, const Rect& box, const std::vector<OverlayLine>& lines,
                 const OverlayMetrics& m) {
  darkenRect(img, box);
  int y = box.y + m.pad;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (i > 0) y += kGapUnits * lines[i].scale;
    drawText(img, box.x + m.pad, y, lines[i].text, lines[i].rgb, lines[i].scale, box);
    y += lineHeight(lines[i]);
  }
}

// ---- colour bar ---------------------------------------------------------------------------

Rgb8 rampColor(const std::vector<std::array<float, 3>>& stops, double u) {
  const std::array<float, 3> c = rampAt(stops, u);
  Rgb8 out{};
  for (int k = 0; k < 3; ++k)
    out[k] = static_cast<std::uint8_t>(std::lround(std::clamp(c[k], 0.0f, 1.0f) * 255.0f));
  return out;
}

// Layout, top to bottom inside the pad: the label line, a gap, the ramp (7 units tall), a gap,
// the line of end values.
Rect colorBarSize(const ColorBarSpec& bar, const OverlayMetrics& m, int imageWidth) {
  const int s = m.scale;
  const int ends = (textWidth(bar.lo) + textWidth(bar.hi) + 6) * s;
  const int w = std::max({imageWidth / 5, textWidth(bar.label) * s, ends});
  const int h = kLineUnits * s + kGapUnits * s + 7 * s + kGapUnits * s + kLineUnits * s;
  return {0, 0, w + 2 * m.pad, h + 2 * m.pad};
}

Rect colorBarRamp(const ColorBarSpec&, const OverlayMetrics& m, const Rect& box) {
  const int s = m.scale;
  return {box.x + m.pad, box.y + m.pad + (kLineUnits + kGapUnits) * s, box.w - 2 * m.pad, 7 * s};
}

void drawColorBar(Image& img, const Rect& box, const ColorBarSpec& bar, const OverlayMetrics& m) {
  const int s = m.scale;
  const Rgb8 white{235, 235, 235};
  darkenRect(img, box);
  drawText(img, box.x + m.pad, box.y + m.pad, bar.label, white, s, box);
  const Rect ramp = colorBarRamp(bar, m, box);
  for (int x = 0; x < ramp.w; ++x) {
    const double u = ramp.w > 1 ? static_cast<double>(x) / (ramp.w - 1) : 0.0;
    fillRect(img, intersect({ramp.x + x, ramp.y, 1, ramp.h}, box), rampColor(bar.stops, u));
  }
  const int y = ramp.y + ramp.h + kGapUnits * s;
  drawText(img, ramp.x, y, bar.lo, white, s, box);
  // textWidth counts one unit of spacing after the last glyph: the right end aligns the glyph.
  drawText(img, ramp.x + ramp.w - (textWidth(bar.hi) - 1) * s, y, bar.hi, white, s, box);
}

}  // namespace partsim
