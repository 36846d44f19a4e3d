#include "io/image_draw.h"

#include <algorithm>
#include <cmath>
#include <vector>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wold-style-cast"
#include <stb/stb_easy_font.h>
#pragma GCC diagnostic pop

namespace partsim {

Rect intersect(const Rect& a, const Rect& b) {
  const int x0 = std::max(a.x, b.x), y0 = std::max(a.y, b.y);
  const int x1 = std::min(a.x + a.w, b.x + b.w), y1 = std::min(a.y + a.h, b.y + b.h);
  return {x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)};
}

void fillRect(Image& img, const Rect& r0, const std::array<std::uint8_t, 3>& rgb) {
  const Rect r = intersect(r0, imageRect(img));
  for (int y = r.y; y < r.y + r.h; ++y)
    for (int x = r.x; x < r.x + r.w; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      p[0] = rgb[0], p[1] = rgb[1], p[2] = rgb[2], p[3] = 255;
    }
}

std::string asciiOnly(const std::string& text) {
  std::string s = text;
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  return s;
}

int textWidth(const std::string& text) {
  std::string s = asciiOnly(text);
  return stb_easy_font_width(s.data());
}

void drawText(Image& img, int x, int y, const std::string& text,
              const std::array<std::uint8_t, 3>& rgb, int scale, const Rect& clip) {
  if (text.empty() || img.empty()) return;
  scale = std::max(scale, 1);
  std::string s = asciiOnly(text);
  struct Vertex {
    float x, y, z;
    unsigned char color[4];
  };
  static_assert(sizeof(Vertex) == 16);
  std::vector<Vertex> quads(s.size() * 80 + 64);  // ~270 bytes (17 vertices) per character
  const int n = stb_easy_font_print(0.0f, 0.0f, s.data(), nullptr, quads.data(),
                                    static_cast<int>(quads.size() * sizeof(Vertex)));
  const Rect bounds = intersect(clip, imageRect(img));
  const auto px = [&](float u) {
    return static_cast<int>(std::lround(u * static_cast<float>(scale)));
  };
  for (int q = 0; q < n; ++q) {
    const Vertex* v = &quads[static_cast<std::size_t>(q) * 4];
    float minX = v[0].x, maxX = v[0].x, minY = v[0].y, maxY = v[0].y;
    for (int k = 1; k < 4; ++k) {
      minX = std::min(minX, v[k].x), maxX = std::max(maxX, v[k].x);
      minY = std::min(minY, v[k].y), maxY = std::max(maxY, v[k].y);
    }
    const int x0 = x + px(minX), x1 = x + px(maxX), y0 = y + px(minY), y1 = y + px(maxY);
    fillRect(img, intersect({x0, y0, x1 - x0, y1 - y0}, bounds), rgb);
  }
}

}  // namespace partsim
