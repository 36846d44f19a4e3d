#include "io/compare_tiles.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "io/integrator_style.h"

namespace partsim {

namespace {

constexpr std::array<std::uint8_t, 3> kTitleColor{245, 245, 245};
constexpr std::array<std::uint8_t, 3> kCostColor{200, 200, 205};
constexpr std::array<std::uint8_t, 3> kErrorColor{255, 214, 96};
constexpr std::array<std::uint8_t, 3> kBalanceColor{128, 204, 255};
constexpr std::array<std::uint8_t, 3> kBannerColor{255, 96, 80};
constexpr std::array<std::uint8_t, 3> kLegendColor{190, 190, 196};

// The widest texts the value lines can hold (the box is sized for them, whatever is shown).
constexpr const char* kCostTemplate = "cost 8888.88 ms/frame";
constexpr const char* kErrorTemplate = "err 8.88e-888 m rms";
constexpr const char* kBalanceTemplate = "balance 8.88e-888";

// p = p/4 + 4: a dark, still faintly see-through backing for text.
void darken(Image& img, const Rect& r0) {
  const Rect r = intersect(r0, imageRect(img));
  for (int y = r.y; y < r.y + r.h; ++y)
    for (int x = r.x; x < r.x + r.w; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      for (int c = 0; c < 3; ++c) p[c] = static_cast<std::uint8_t>(p[c] / 4 + 4);
      p[3] = 255;
    }
}

}  // namespace

Rect TileGrid::tile(int i) const {
  const int c = i % cols, r = i / cols;
  return {x0 + c * (tileW + kTileGap), y0 + r * (tileH + kTileGap), tileW, tileH};
}

TileGrid layoutTiles(int width, int height, int tiles, double aspect) {
  TileGrid best;
  best.width = width;
  best.height = height;
  best.tiles = std::max(1, tiles);
  const int n = best.tiles;
  double bestScore = std::numeric_limits<double>::infinity();
  for (int cols = n; cols >= 1; --cols) {  // more columns first: they win ties
    const int rows = (n + cols - 1) / cols;
    if ((rows - 1) * cols >= n) continue;  // a whole row would be empty
    const int tw = (width - (cols - 1) * kTileGap) / cols;
    const int th = (height - (rows - 1) * kTileGap) / rows;
    if (tw < 1 || th < 1) continue;
    const double score =
        std::abs(std::log((static_cast<double>(tw) / th) / aspect)) + 0.25 * (cols * rows - n);
    if (score < bestScore - 1e-12) {
      bestScore = score;
      best.cols = cols;
      best.rows = rows;
      best.tileW = tw;
      best.tileH = th;
    }
  }
  if (!std::isfinite(bestScore)) {  // too small for any grid: one row, degenerate tiles
    best.cols = n;
    best.rows = 1;
    best.tileW = std::max(0, (width - (n - 1) * kTileGap) / n);
    best.tileH = height;
  }
  best.x0 = (width - (best.cols * best.tileW + (best.cols - 1) * kTileGap)) / 2;
  best.y0 = (height - (best.rows * best.tileH + (best.rows - 1) * kTileGap)) / 2;
  return best;
}

Rect LabelLayout::line(int i) const {
  return {box.x, box.y + pad + i * lineHeight, box.w, lineHeight};
}

LabelLayout labelLayout(int tileW, int tileH, const std::string& title) {
  const int units = std::max({textWidth(title) + kMarkerUnits, textWidth(kCostTemplate),
                              textWidth(kErrorTemplate), textWidth(kBalanceTemplate)});
  LabelLayout l;
  // About 1/160 of the tile height per font unit (caps are 7 units): scale 2 in a 1280x720
  // frame of 2x2 or 3x2 tiles; smaller if the box would not fit the tile's width.
  l.scale = std::clamp(tileH / 160, 1, 4);
  while (l.scale > 1 && units * l.scale + 2 * (3 * l.scale) + 2 * (2 * l.scale) > tileW) --l.scale;
  const int s = l.scale;
  l.pad = 3 * s;
  l.lineHeight = 10 * s;
  const int margin = 2 * s;
  l.box = {
      margin, margin, std::min(units * s + 2 * l.pad, std::max(0, tileW - 2 * margin)),
      std::min(kLabelLines * l.lineHeight + 2 * l.pad - 2 * s, std::max(0, tileH - 2 * margin))};
  return l;
}

int LabelLayout::markerX(const std::string& title) const {
  return box.x + pad + (textWidth(title) + kMarkerUnits / 2) * scale;
}

void fillBackground(Image& img) { fillRect(img, imageRect(img), kCompareBackground); }

void blitTile(Image& frame, const Image& tile, const Rect& at) {
  const Rect r = intersect({at.x, at.y, std::min(at.w, tile.width), std::min(at.h, tile.height)},
                           imageRect(frame));
  for (int y = r.y; y < r.y + r.h; ++y)
    std::copy_n(tile.pixel(r.x - at.x, y - at.y), 4 * static_cast<std::size_t>(r.w),
                frame.pixel(r.x, y));
}

void drawTileLabel(Image& frame, const Rect& at, const TileLabel& label) {
  const LabelLayout l = labelLayout(at.w, at.h, label.title);
  const Rect box{at.x + l.box.x, at.y + l.box.y, l.box.w, l.box.h};
  darken(frame, box);
  const std::string* lines[kLabelLines] = {&label.title, &label.cost, &label.error, &label.balance};
  const std::array<std::uint8_t, 3>* colors[kLabelLines] = {&kTitleColor, &kCostColor, &kErrorColor,
                                                            &kBalanceColor};
  const Rect inner{box.x + l.pad, box.y, std::max(0, box.w - 2 * l.pad), box.h};
  for (int i = 0; i < kLabelLines; ++i)
    drawText(frame, box.x + l.pad, box.y + l.pad + i * l.lineHeight, *lines[i], *colors[i], l.scale,
             inner);
  // The marker only where the (possibly clipped) box holds it whole.
  if (label.integrator.empty() || l.markerX(label.title) + l.markerR() >= l.box.x + l.box.w) return;
  const IntegratorStyle style = integratorStyle(label.integrator);
  drawMarker(frame, at.x + l.markerX(label.title), at.y + l.markerY(), l.markerR(), style.marker,
             style.rgb);
}

void greyOut(Image& frame, const Rect& at) {
  const Rect r = intersect(at, imageRect(frame));
  for (int y = r.y; y < r.y + r.h; ++y)
    for (int x = r.x; x < r.x + r.w; ++x) {
      std::uint8_t* p = frame.pixel(x, y);
      // Rec. 601 luma in 8-bit fixed point, then to 45 % plus a little lift.
      const int luma = (77 * p[0] + 150 * p[1] + 29 * p[2]) >> 8;
      const auto g = static_cast<std::uint8_t>(luma * 45 / 100 + 16);
      p[0] = p[1] = p[2] = g;
      p[3] = 255;
    }
}

void drawBanner(Image& frame, const Rect& at, const std::string& text) {
  int scale = std::clamp(at.h / 120, 1, 5);
  const int units = textWidth(text);
  while (scale > 1 && (units + 8) * scale > at.w) --scale;
  const int w = std::min(at.w, (units + 8) * scale), h = std::min(at.h, 15 * scale);
  const Rect box{at.x + (at.w - w) / 2, at.y + (at.h - h) / 2, w, h};
  fillRect(frame, box, kBannerColor);
  const Rect inner{box.x + scale, box.y + scale, std::max(0, w - 2 * scale),
                   std::max(0, h - 2 * scale)};
  fillRect(frame, inner, {20, 8, 8});
  drawText(frame, box.x + 4 * scale, box.y + 4 * scale, text, kBannerColor, scale, inner);
}

void drawTextLines(Image& frame, const Rect& at, const std::vector<std::string>& lines) {
  int units = 1;
  for (const auto& s : lines) units = std::max(units, textWidth(s));
  int scale = std::clamp(at.h / 160, 1, 4);
  while (scale > 1 && (units + 8) * scale > at.w) --scale;
  for (std::size_t i = 0; i < lines.size(); ++i)
    drawText(frame, at.x + 4 * scale, at.y + 4 * scale + static_cast<int>(i) * 11 * scale, lines[i],
             kLegendColor, scale, at);
}

}  // namespace partsim
