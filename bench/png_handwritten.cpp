// png_handwritten.cpp — partsim's PNG encoder before it moved to stb_image_write (src/io/png.cpp):
// RGBA -> filtered RGB scanlines in one pass, one libdeflate call, IHDR/IDAT/IEND written by
// hand. Kept as bench_png's "before" row: the same frame, the same settings, side by side.
#include <libdeflate.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "core/image.h"
#include "io/deflate_compressor.h"
#include "io/png.h"

namespace handwritten {
namespace {

inline std::uint8_t paeth(int a, int b, int c) {
  const int p = a + b - c;
  const int pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return static_cast<std::uint8_t>(pa <= pb && pa <= pc ? a : pb <= pc ? b : c);
}

// Filters one RGB row `cur` (with `prev` the row above, all zero for the first row) into
// `out` with filter type `f` (PNG filter types 0..4); bytes per pixel 3.
void filterRow(int f, const std::uint8_t* cur, const std::uint8_t* prev, std::size_t n,
               std::uint8_t* out) {
  switch (f) {
    case 0:
      std::memcpy(out, cur, n);
      break;
    case 1:
      for (std::size_t i = 0; i < 3 && i < n; ++i) out[i] = cur[i];
      for (std::size_t i = 3; i < n; ++i) out[i] = static_cast<std::uint8_t>(cur[i] - cur[i - 3]);
      break;
    case 2:
      for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<std::uint8_t>(cur[i] - prev[i]);
      break;
    case 3:
      for (std::size_t i = 0; i < 3 && i < n; ++i)
        out[i] = static_cast<std::uint8_t>(cur[i] - (prev[i] >> 1));
      for (std::size_t i = 3; i < n; ++i)
        out[i] = static_cast<std::uint8_t>(cur[i] - ((cur[i - 3] + prev[i]) >> 1));
      break;
    default:
      for (std::size_t i = 0; i < 3 && i < n; ++i)
        out[i] = static_cast<std::uint8_t>(cur[i] - prev[i]);
      for (std::size_t i = 3; i < n; ++i)
        out[i] = static_cast<std::uint8_t>(cur[i] - paeth(cur[i - 3], prev[i], prev[i - 3]));
      break;
  }
}

// Sum of the filtered bytes as signed values: libpng's heuristic for picking a row's filter.
unsigned long rowCost(const std::uint8_t* row, std::size_t n) {
  unsigned long s = 0;
  for (std::size_t i = 0; i < n; ++i)
    s += static_cast<unsigned long>(std::abs(static_cast<std::int8_t>(row[i])));
  return s;
}

void append(std::vector<std::uint8_t>& out, const std::uint8_t* data, std::size_t n) {
  const std::size_t at = out.size();
  out.resize(at + n);
  std::memcpy(out.data() + at, data, n);
}

void put32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  const std::uint8_t b[4] = {static_cast<std::uint8_t>(v >> 24), static_cast<std::uint8_t>(v >> 16),
                             static_cast<std::uint8_t>(v >> 8), static_cast<std::uint8_t>(v)};
  append(out, b, 4);
}

// Appends a chunk whose data is already at out[at + 8 ...] (length and type get written).
void closeChunk(std::vector<std::uint8_t>& out, std::size_t at, const char* type) {
  const std::size_t len = out.size() - at - 8;
  for (int k = 0; k < 4; ++k) out[at + k] = static_cast<std::uint8_t>(len >> (24 - 8 * k));
  std::memcpy(&out[at + 4], type, 4);
  put32(out, libdeflate_crc32(0, &out[at + 4], len + 4));
}

}  // namespace

// The bytes of an RGB PNG of `img` (valid settings and image assumed: bench use only).
std::vector<std::uint8_t> handwrittenPng(const partsim::Image& img,
                                         const partsim::PngEncoding& how) {
  const std::size_t w = static_cast<std::size_t>(img.width);
  const std::size_t h = static_cast<std::size_t>(img.height);
  const std::size_t rowBytes = 3 * w;
  const std::size_t stride = rowBytes + 1;

  // Scanlines: filter byte + filtered RGB, rows top to bottom. The big buffers are kept per
  // thread: fresh ones would be fresh pages (mmap'ed by glibc), faulted in on every frame.
  thread_local std::vector<std::uint8_t> raw, rows, trial, packedBuf;
  raw.resize(stride * h);
  rows.assign(2 * rowBytes, 0);  // current and previous RGB row
  trial.resize(how.filter == 5 ? 5 * rowBytes : 0);
  for (std::size_t y = 0; y < h; ++y) {
    std::uint8_t* cur = rows.data() + (y & 1) * rowBytes;
    const std::uint8_t* prev = rows.data() + ((y + 1) & 1) * rowBytes;
    if (y == 0) std::memset(rows.data() + rowBytes, 0, rowBytes);
    const std::uint8_t* src = img.rgba.data() + y * w * 4;
    std::uint8_t* line = raw.data() + y * stride;
    if (how.filter == 0) {  // the default: RGBA -> RGB straight into the scanline
      line[0] = 0;
      std::uint8_t* o = line + 1;
      for (std::size_t x = 0; x < w; ++x, src += 4, o += 3) {
        o[0] = src[0];
        o[1] = src[1];
        o[2] = src[2];
      }
      continue;
    }
    if (how.filter == 1) {  // RGBA -> SUB-filtered RGB in one pass
      line[0] = 1;
      std::uint8_t* o = line + 1;
      std::uint8_t pr = 0, pg = 0, pb = 0;
      for (std::size_t x = 0; x < w; ++x, src += 4, o += 3) {
        o[0] = static_cast<std::uint8_t>(src[0] - pr);
        o[1] = static_cast<std::uint8_t>(src[1] - pg);
        o[2] = static_cast<std::uint8_t>(src[2] - pb);
        pr = src[0];
        pg = src[1];
        pb = src[2];
      }
      continue;
    }
    for (std::size_t x = 0; x < w; ++x) {
      cur[3 * x] = src[4 * x];
      cur[3 * x + 1] = src[4 * x + 1];
      cur[3 * x + 2] = src[4 * x + 2];
    }
    if (how.filter < 5) {
      line[0] = static_cast<std::uint8_t>(how.filter);
      filterRow(how.filter, cur, prev, rowBytes, line + 1);
    } else {  // per row, the filter whose output has the smallest sum of |signed byte|
      int best = 0;
      unsigned long bestCost = ~0ul;
      for (int f = 0; f < 5; ++f) {
        std::uint8_t* t = trial.data() + static_cast<std::size_t>(f) * rowBytes;
        filterRow(f, cur, prev, rowBytes, t);
        const unsigned long c = rowCost(t, rowBytes);
        if (c < bestCost) bestCost = c, best = f;
      }
      line[0] = static_cast<std::uint8_t>(best);
      std::memcpy(line + 1, trial.data() + static_cast<std::size_t>(best) * rowBytes, rowBytes);
    }
  }

  libdeflate_compressor* z = partsim::deflateCompressorFor(how.level);
  if (z == nullptr)
    throw std::runtime_error("cannot encode PNG: out of memory (deflate compressor)");
  packedBuf.resize(libdeflate_zlib_compress_bound(z, raw.size()));
  const std::size_t packed =
      libdeflate_zlib_compress(z, raw.data(), raw.size(), packedBuf.data(), packedBuf.size());
  if (packed == 0 || packed > 0x7fffffffu)
    throw std::runtime_error("cannot encode PNG: deflate failed");

  std::vector<std::uint8_t> out;
  out.reserve(8 + 25 + 12 + packed + 12);
  const std::uint8_t signature[8] = {137, 80, 78, 71, 13, 10, 26, 10};
  append(out, signature, 8);
  std::size_t at = out.size();
  out.resize(at + 8);
  put32(out, static_cast<std::uint32_t>(w));
  put32(out, static_cast<std::uint32_t>(h));
  const std::uint8_t ihdr[5] = {8, 2, 0, 0,
                                0};  // 8 bits, RGB, deflate, adaptive filters, no interlace
  append(out, ihdr, 5);
  closeChunk(out, at, "IHDR");
  at = out.size();
  out.resize(at + 8);
  append(out, packedBuf.data(), packed);
  closeChunk(out, at, "IDAT");
  at = out.size();
  out.resize(at + 8);
  closeChunk(out, at, "IEND");
  return out;
}

}  // namespace handwritten
