// png.h — PNG files: write with stb_image_write (deflate via zlib at a fast level),
// read with stb_image (for diff and tests). Writes go to a temporary name and are
// renamed when complete, so a reader never sees half a file.
//
// Encoding settings (measured, see src/io/png.cpp): every row uses the SUB filter and
// zlib's Z_RLE strategy — about 4x faster than stb's defaults for ~5 % more bytes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"

namespace partsim {

// Writes `img` (RGBA, top row first) as an RGB PNG (alpha dropped: frames are opaque).
// Throws RunError on failure and leaves no file behind.
void writePng(const std::string& path, const Image& img);

// The bytes writePng writes (a complete RGB PNG file). Throws RunError on failure.
// Thread-safe: workers may encode concurrently.
std::vector<std::uint8_t> encodePng(const Image& img);

// Reads any PNG into RGBA. Throws InputError naming the path on failure.
Image readPng(const std::string& path);

}  // namespace partsim
