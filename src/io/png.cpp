// png.cpp — PNG writing: our own encoder (RGBA -> filtered RGB scanlines in one pass, deflate
// by libdeflate, IHDR/IDAT/IEND chunks); PNG reading through stb_image.
//
// stb_image is compiled here, and only here, as `static` functions (STB_IMAGE_STATIC): no stb
// symbol leaves this file, so nothing can clash with the copy in Debian's libstb.
//
// Default settings (PngEncoding in png.h): no row filter, libdeflate level 1 — the fastest
// setting tried on rendered frames, for files about as small as the SUB filter's. The
// scanline pass converts RGBA to (filtered) RGB in one pass; the rest is deflate. The pixels
// are lossless whatever the settings (tests/test_png.cpp round-trips them).
// (measurements: docs/notes-render-io.md#pngcpp)
#include "io/png.h"

#include <libdeflate.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "core/error.h"
#include "io/atomic_file.h"

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#define STBI_NO_STDIO
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#include <stb/stb_image.h>
#pragma GCC diagnostic pop

namespace partsim {

namespace {

void checkImage(const Image& img) {
  if (img.width <= 0 || img.height <= 0 ||
      img.rgba.size() != static_cast<std::size_t>(img.width) * img.height * 4) {
    throw RunError("cannot encode PNG: invalid image " + std::to_string(img.width) + "x" +
                   std::to_string(img.height) + " with " + std::to_string(img.rgba.size()) +
                   " bytes");
  }
  // stb computes (w*3+1)*h in int.
  if ((static_cast<long long>(img.width) * 3 + 1) * img.height > INT_MAX / 2) {
    throw RunError("cannot encode PNG: image " + std::to_string(img.width) + "x" +
                   std::to_string(img.height) + " is too large");
  }
}

}  // namespace

namespace {

// One compressor per thread and level (libdeflate compressors are not thread-safe, and
// allocating one costs more than a small frame's compression).
libdeflate_compressor* compressorFor(int level) {
  struct Slot {
    int level = -1;
    libdeflate_compressor* c = nullptr;
    ~Slot() { libdeflate_free_compressor(c); }
  };
  thread_local Slot slot;
  if (slot.c == nullptr || slot.level != level) {
    libdeflate_free_compressor(slot.c);
    slot.c = libdeflate_alloc_compressor(level);
    slot.level = slot.c ? level : -1;
  }
  return slot.c;
}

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

std::vector<std::uint8_t> encodePng(const Image& img) { return encodePng(img, PngEncoding{}); }

std::vector<std::uint8_t> encodePng(const Image& img, const PngEncoding& how) {
  checkImage(img);
  if (how.filter < 0 || how.filter > 5 || how.level < 0 || how.level > 12) {
    throw RunError("cannot encode PNG: filter " + std::to_string(how.filter) + " / level " +
                   std::to_string(how.level) + " out of range");
  }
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

  libdeflate_compressor* z = compressorFor(how.level);
  if (z == nullptr) throw RunError("cannot encode PNG: out of memory (deflate compressor)");
  packedBuf.resize(libdeflate_zlib_compress_bound(z, raw.size()));
  const std::size_t packed =
      libdeflate_zlib_compress(z, raw.data(), raw.size(), packedBuf.data(), packedBuf.size());
  if (packed == 0 || packed > 0x7fffffffu) throw RunError("cannot encode PNG: deflate failed");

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

void writePng(const std::string& path, const Image& img) {
  std::vector<std::uint8_t> bytes;
  try {
    bytes = encodePng(img);
  } catch (const RunError& e) {
    throw RunError("cannot write '" + path + "': " + e.what());
  }
  const std::string tmp = writeTempFile(path, bytes.data(), bytes.size());
  publishFile(tmp, path);
}

Image readPng(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    const int err = errno;
    throw InputError("cannot read PNG '" + path + "': " + errnoText(err));
  }
  std::vector<unsigned char> bytes;
  unsigned char buf[1 << 16];
  std::size_t got = 0;
  while ((got = std::fread(buf, 1, sizeof buf, f)) > 0) bytes.insert(bytes.end(), buf, buf + got);
  const bool failed = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  if (failed) throw InputError("cannot read PNG '" + path + "': " + errnoText(err));
  if (bytes.size() > static_cast<std::size_t>(INT_MAX)) {
    throw InputError("cannot read PNG '" + path + "': file too large");
  }
  int w = 0, h = 0, channels = 0;
  unsigned char* pixels =
      stbi_load_from_memory(bytes.data(), static_cast<int>(bytes.size()), &w, &h, &channels, 4);
  if (pixels == nullptr) {
    throw InputError("cannot read PNG '" + path + "': " + stbi_failure_reason());
  }
  Image img;
  img.width = w;
  img.height = h;
  img.rgba.assign(pixels, pixels + static_cast<std::size_t>(w) * h * 4);
  stbi_image_free(pixels);
  return img;
}

}  // namespace partsim
