// png.h — PNG files: write with stb_image_write (filtered RGB scanlines deflated by
// libdeflate), read with stb_image (for diff and tests). Writes go to a temporary name and
// are renamed when complete, so a reader never sees half a file.
//
// Encoding settings: by default no row filter and libdeflate level 1 (PngEncoding below),
// chosen for speed at files no larger than stb_image_write's defaults give.
// (measurements: docs/notes-render-io.md#pngcpp)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"

namespace partsim {

// Writes `img` (RGBA, top row first) as an RGB PNG (alpha dropped: frames are opaque).
// Throws RunError on failure and leaves no file behind.
void writePng(const std::string& path, const Image& img);

// How to encode. filter: a PNG filter type used for every row (0 none, 1 sub, 2 up,
// 3 average, 4 Paeth) or 5 = chosen per row by libpng's heuristic (smallest sum of
// |signed bytes|). level: libdeflate compression level 0..12. Any setting decodes to the
// same pixels; they trade time for bytes (bench/bench_png measures them).
struct PngEncoding {
  int filter = 0;
  int level = 1;
};

// The bytes writePng writes (a complete RGB PNG file). Throws RunError on failure.
// Thread-safe: workers may encode concurrently.
std::vector<std::uint8_t> encodePng(const Image& img);
std::vector<std::uint8_t> encodePng(const Image& img, const PngEncoding& how);

// Reads any PNG into RGBA. Throws InputError naming the path on failure.
Image readPng(const std::string& path);

}  // namespace partsim
