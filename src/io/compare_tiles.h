// compare_tiles.h — the picture of `partsim compare`: a grid of equal tiles (one per
// integrator) inside one video frame, and the text drawn on them — a label box in each tile's
// top-left corner (name and dt, cost per frame, error, energy balance), an "UNSTABLE" banner and
// greying for a tile that blew up, and a legend in a spare cell.
// Text is stb_easy_font rasterised on the CPU into the Image (after read-back): deterministic,
// independent of the GL driver, and it leaves every pixel outside the boxes as rendered.
// All geometry depends only on sizes and the tile's title, never on the values shown, so
// two runs differ at most inside the cost line (measured wall time).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "io/image_draw.h"

namespace partsim {

// `tiles` equal cells in `cols` x `rows`, kTileGap pixels apart, the grid centred in a
// width x height frame (the few pixels left over are background).
struct TileGrid {
  int width = 0, height = 0;  // the whole frame
  int cols = 1, rows = 1;
  int tileW = 0, tileH = 0;
  int x0 = 0, y0 = 0;  // top-left of tile 0
  int tiles = 0;
  Rect tile(int i) const;  // row-major: tile i is at column i % cols, row i / cols
  int cells() const { return cols * rows; }
};
inline constexpr int kTileGap = 2;

// Chooses cols x rows for `tiles` tiles in a width x height frame: the tile aspect closest
// to `aspect` (the scene's own width/height: its camera was framed for it), a quarter of a
// unit of |log aspect ratio| per empty cell, ties to more columns. tileW, tileH may come out
// below 2 for absurd sizes; the caller rejects those.
TileGrid layoutTiles(int width, int height, int tiles, double aspect);

// The label box of a tile, relative to the tile's top-left corner: kLabelLines lines of text
// at `scale` pixels per font unit, room for a marker after the title. Its size depends on the
// tile size and the title only.
struct LabelLayout {
  int scale = 1;
  int pad = 3;
  int lineHeight = 10;
  Rect box;
  Rect line(int i) const;  // the strip of line i, the full width of the box
  // The marker after `title` in line 0: centre and circumradius, relative to the tile.
  int markerX(const std::string& title) const;
  int markerY() const { return box.y + pad + 3 * scale; }
  int markerR() const { return 4 * scale; }
};
inline constexpr int kLabelLines = 4;  // title, cost, error, balance
inline constexpr int kCostLine = 1;    // the only line whose text is not deterministic
LabelLayout labelLayout(int tileW, int tileH, const std::string& title);

// What a tile's label says (already formatted, one string per line).
struct TileLabel {
  std::string title;            // e.g. "rk4  dt 16.67 ms"
  std::string cost;             // e.g. "cost 0.412 ms/frame"
  std::string error;            // e.g. "err 1.23e-03 m rms"
  std::string balance;          // e.g. "balance 4.56e-02" (|E - E0 - W_nc| / |E0|)
  std::string integrator = {};  // its marker (integrator_style.h) follows the title; "" none
};
// Font units kept after the title for the integrator's marker.
inline constexpr int kMarkerUnits = 12;

inline constexpr std::array<std::uint8_t, 3> kCompareBackground{12, 12, 16};

// Fills the whole image with kCompareBackground.
void fillBackground(Image& img);
// Copies `tile` (tileW x tileH) into `frame` at `at`.
void blitTile(Image& frame, const Image& tile, const Rect& at);
// Draws the label box of the tile at `at`: darkens the box (to a quarter) and draws the lines,
// the integrator's marker in its colour after the title.
void drawTileLabel(Image& frame, const Rect& at, const TileLabel& label);
// Greys the rectangle (luminance, darkened): a tile frozen on its last good frame.
void greyOut(Image& frame, const Rect& at);
// A red-framed banner centred in the tile: e.g. "UNSTABLE at t = 0.533 s".
void drawBanner(Image& frame, const Rect& at, const std::string& text);
// Lines of text (left-aligned) in the rectangle, e.g. the legend in an empty cell.
void drawTextLines(Image& frame, const Rect& at, const std::vector<std::string>& lines);

// Text at (x, y), `scale` pixels per font unit, clipped to `clip` and to the image.
void drawTextClipped(Image& img, int x, int y, const std::string& text,
                     const std::array<std::uint8_t, 3>& rgb, int scale, const Rect& clip);
int textWidthUnits(const std::string& text);  // stb_easy_font width at scale 1

}  // namespace partsim
