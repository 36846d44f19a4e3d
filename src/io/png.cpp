// png.cpp — PNG files through stb: writing by stb_image_write with libdeflate as its
// compressor (STBIW_ZLIB_COMPRESS) and CRC (STBIW_CRC32) and the row filter forced
// (stbi_write_force_png_filter); reading by stb_image.
//
// stb_image and stb_image_write are compiled here, and only here, as `static` functions
// (STB_*_STATIC): no stb symbol leaves this file, so nothing can clash with the copy in
// Debian's libstb.
//
// Default settings (PngEncoding in png.h): no row filter, libdeflate level 1 — the fastest
// setting tried on rendered frames, for files about as small as the SUB filter's. RGBA is
// copied to RGB first (stb writes the channels it is given); stb copies the rows behind their
// filter bytes, libdeflate compresses them into one IDAT chunk. The pixels are lossless
// whatever the settings (tests/test_png.cpp round-trips them), and the files are byte for
// byte those of the hand-written encoder this replaced (bench/png_handwritten.cpp).
// Limits: stb's filter setting is one global, so a call with a non-default filter runs alone.
// (measurements: docs/notes-render-io.md#pngcpp)
#include "io/png.h"

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <vector>

#include "core/error.h"
#include "io/atomic_file.h"
#include "io/deflate_compressor.h"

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

// The libdeflate level of this thread's encodePng call (stb passes its own global level to
// the compressor; this one is per thread, so concurrent calls may use different levels).
thread_local int tlsLevel = 1;

// stb's STBIW_ZLIB_COMPRESS: zlib stream of data[len] by libdeflate, in a buffer that stb
// frees with STBIW_FREE (free); nullptr on failure.
unsigned char* deflateForStb(unsigned char* data, int len, int* outLen, int /*stbQuality*/) {
  libdeflate_compressor* z = deflateCompressorFor(tlsLevel);
  if (z == nullptr) return nullptr;
  const std::size_t bound = libdeflate_zlib_compress_bound(z, static_cast<std::size_t>(len));
  auto* out = static_cast<unsigned char*>(std::malloc(bound));
  if (out == nullptr) return nullptr;
  const std::size_t packed =
      libdeflate_zlib_compress(z, data, static_cast<std::size_t>(len), out, bound);
  if (packed == 0 || packed > static_cast<std::size_t>(INT_MAX / 2)) {
    std::free(out);
    return nullptr;
  }
  *outLen = static_cast<int>(packed);
  return out;
}

unsigned int crcForStb(const unsigned char* data, int len) {
  return libdeflate_crc32(0, data, static_cast<std::size_t>(len));
}

}  // namespace
}  // namespace partsim

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#define STBI_NO_STDIO
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO
#define STBIW_ZLIB_COMPRESS partsim::deflateForStb
#define STBIW_CRC32 partsim::crcForStb
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#include <stb/stb_image.h>
#include <stb/stb_image_write.h>
#pragma GCC diagnostic pop

namespace partsim {
namespace {

// stb's filter setting is one global (stbi_write_force_png_filter) read at the start of each
// write: calls with the default filter share it, a call with another one holds it alone.
std::shared_mutex& filterSetting() {
  static std::shared_mutex m;
  return m;
}
constexpr int kDefaultFilter = PngEncoding{}.filter;
const bool kDefaultFilterSet = (stbi_write_force_png_filter = kDefaultFilter, true);

// stb's filter value for ours: 0..4 the same, 5 (per row) is stb's -1.
int stbFilter(int filter) { return filter == 5 ? -1 : filter; }

// RGBA -> RGB into a buffer kept per thread (a fresh 2.7 MB one per 720p frame would be
// fresh pages, faulted in on every frame).
const std::uint8_t* rgbOf(const Image& img) {
  thread_local std::vector<std::uint8_t> rgb;
  const std::size_t n = static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height);
  rgb.resize(3 * n);
  const std::uint8_t* s = img.rgba.data();
  std::uint8_t* o = rgb.data();
  for (std::size_t i = 0; i < n; ++i, s += 4, o += 3) {
    o[0] = s[0];
    o[1] = s[1];
    o[2] = s[2];
  }
  return rgb.data();
}

std::vector<std::uint8_t> stbEncode(const Image& img, const PngEncoding& how) {
  const std::uint8_t* rgb = rgbOf(img);
  tlsLevel = how.level;
  int len = 0;
  unsigned char* png = nullptr;
  if (how.filter == kDefaultFilter) {
    std::shared_lock<std::shared_mutex> shared(filterSetting());
    png = stbi_write_png_to_mem(rgb, img.width * 3, img.width, img.height, 3, &len);
  } else {
    std::unique_lock<std::shared_mutex> alone(filterSetting());
    stbi_write_force_png_filter = stbFilter(how.filter);
    png = stbi_write_png_to_mem(rgb, img.width * 3, img.width, img.height, 3, &len);
    stbi_write_force_png_filter = kDefaultFilter;
  }
  if (png == nullptr) throw RunError("cannot encode PNG: out of memory or deflate failed");
  std::vector<std::uint8_t> out(png, png + len);
  STBIW_FREE(png);
  return out;
}

}  // namespace

std::vector<std::uint8_t> encodePng(const Image& img) { return encodePng(img, PngEncoding{}); }

std::vector<std::uint8_t> encodePng(const Image& img, const PngEncoding& how) {
  checkImage(img);
  if (how.filter < 0 || how.filter > 5 || how.level < 0 || how.level > 12) {
    throw RunError("cannot encode PNG: filter " + std::to_string(how.filter) + " / level " +
                   std::to_string(how.level) + " out of range");
  }
  (void)kDefaultFilterSet;
  return stbEncode(img, how);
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
