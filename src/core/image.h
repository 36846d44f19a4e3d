// image.h — an 8-bit RGBA image, rows stored top to bottom (the way PNGs are).
// The renderer produces these; the PNG/video sinks and the diff consume them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace partsim {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;  // width*height*4 bytes, row 0 = top

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(static_cast<std::size_t>(w) * h * 4, 0) {}

  std::uint8_t* pixel(int x, int y) { return &rgba[(static_cast<std::size_t>(y) * width + x) * 4]; }
  const std::uint8_t* pixel(int x, int y) const {
    return &rgba[(static_cast<std::size_t>(y) * width + x) * 4];
  }
  bool empty() const { return rgba.empty(); }
};

}  // namespace partsim
