// overlay_draw.h — the overlay's pixels (app/overlay.h decides what to draw where): lines of
// text in a translucent dark box, and a colour bar, drawn with image_draw.h's stb_easy_font
// text onto a finished RGBA frame. Integer arithmetic only: the same input gives the same
// pixels on every machine.
//
// Sizes follow the frame height H: text is drawn at `scale` pixels per font unit with
// scale = ceil(0.015 H / 7), so a capital letter (7 units) is at least 1.5 % of H (readable on
// a projector): 1 px/unit up to 466 rows (7 px capitals), 3 at 1080 rows (21 px).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "io/image_draw.h"

namespace partsim {

using Rgb8 = std::array<std::uint8_t, 3>;

struct OverlayMetrics {
  int scale = 1;       // pixels per font unit of ordinary lines
  int titleScale = 2;  // of the title and the lane labels (scale + 1)
  int pad = 3;         // inside a box, around its text (pixels)
  int margin = 4;      // between a box and the frame's edge (pixels)
  static OverlayMetrics forHeight(int height);
};

// One line of text at `scale` pixels per font unit.
struct OverlayLine {
  std::string text;
  int scale = 1;
  Rgb8 rgb{235, 235, 235};
};

// The box around `lines` (stacked top to bottom, a line 9 units tall with 2 units between
// lines, `pad` all round), at least `minTextWidth` pixels of text wide; x = y = 0.
Rect textBoxSize(const std::vector<OverlayLine>& lines, const OverlayMetrics& m,
                 int minTextWidth = 0);
// Darkens `box` (clipped to the image) to 40 % of its brightness: the translucent dark box
// behind overlay text (black at 60 % opacity), then draws `lines` left-aligned inside it.
void drawTextBox(Image& img, const Rect& box, const std::vector<OverlayLine>& lines,
                 const OverlayMetrics& m);
void darkenRect(Image& img, const Rect& box);

// A colour bar: `label` (e.g. "speed (m/s)") above a horizontal ramp through `stops` (evenly
// spaced, linearly interpolated, as sim/emitter.h's ColorMap::at), `lo` under its left end
// and `hi` under its right end, all in a dark box.
struct ColorBarSpec {
  std::string label, lo, hi;
  std::vector<std::array<float, 3>> stops;  // 0..1 per channel; at least one
};
Rect colorBarSize(const ColorBarSpec& bar, const OverlayMetrics& m, int imageWidth);
// The ramp's own rectangle inside a bar box of colorBarSize at `box`.
Rect colorBarRamp(const ColorBarSpec& bar, const OverlayMetrics& m, const Rect& box);
void drawColorBar(Image& img, const Rect& box, const ColorBarSpec& bar, const OverlayMetrics& m);
// The ramp's colour at u in [0, 1], as 8-bit (each channel rounded from 255 × the value).
Rgb8 rampColor(const std::vector<std::array<float, 3>>& stops, double u);

}  // namespace partsim
