// image_draw.h — the few CPU drawing operations on an RGBA Image that the contact sheets
// (`diff`, `gallery`) and the compare tiles share: rectangles, clipping and text in
// stb_easy_font (ASCII; other bytes are drawn as '?'), rasterised as filled quads at an
// integer scale. Everything clips to the image; nothing here reads or writes GL.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "core/image.h"

namespace partsim {

struct Rect {
  int x = 0, y = 0, w = 0, h = 0;
  bool contains(int px, int py) const { return px >= x && px < x + w && py >= y && py < y + h; }
};

Rect intersect(const Rect& a, const Rect& b);  // empty (w or h 0) when they do not overlap
inline Rect imageRect(const Image& img) { return {0, 0, img.width, img.height}; }

// Sets every pixel of r (clipped to the image) to rgb, alpha 255.
void fillRect(Image& img, const Rect& r, const std::array<std::uint8_t, 3>& rgb);

// `text` with bytes outside printable ASCII replaced by '?'.
std::string asciiOnly(const std::string& text);

// Width of `text` in font units (pixels at scale 1; about 6 per character).
int textWidth(const std::string& text);

// Draws `text` with its top-left corner at (x, y), `scale` pixels per font unit (caps are 7
// units tall), clipped to `clip` and to the image.
void drawText(Image& img, int x, int y, const std::string& text,
              const std::array<std::uint8_t, 3>& rgb, int scale, const Rect& clip);
inline void drawText(Image& img, int x, int y, const std::string& text,
                     const std::array<std::uint8_t, 3>& rgb, int scale = 1) {
  drawText(img, x, y, text, rgb, scale, imageRect(img));
}

}  // namespace partsim
