// png.cpp — PNG writing through stb_image_write with zlib doing the deflate, reading
// through stb_image.
//
// Both stb implementations are compiled here, and only here, as `static` functions
// (STB_IMAGE_WRITE_STATIC / STB_IMAGE_STATIC): no stb symbol leaves this file, so
// nothing can clash with (or be interposed by) the copy in Debian's libstb.
//
// Measured on a rendered-looking 1280x720 frame (gradient sky, perspective checker
// ground, ~1000 shaded antialiased discs; 2-core Debian 12 box, best of 5):
//   stb defaults (own deflate q8, per-row filter search)   100 ms  884 KiB
//   stb deflate, filter 0                                     72 ms 1224 KiB
//   zlib level 1, SUB                                         21 ms  813 KiB
//   zlib level 3, SUB                                         33 ms  746 KiB
//   zlib level 1, Paeth                                       26 ms  796 KiB
//   zlib Z_RLE (any level), SUB                               18 ms  843 KiB   <- used
//   zlib Z_RLE, Paeth                                         24 ms  756 KiB
// and on a calmer frame (~400 discs): defaults 66 ms / 478 KiB, ours 11.6 ms / 453 KiB.
// Z_RLE ignores the level; deflate itself is ~85 % of our time (zlib-bound).
#include "io/png.h"

#include <zlib.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>

#include "core/error.h"
#include "io/atomic_file.h"

namespace {

constexpr int kPngFilter = 1;  // SUB for every row
constexpr int kZlibLevel = 1;  // ignored by Z_RLE, kept for a strategy switch
constexpr int kZlibStrategy = Z_RLE;

// stb_image_write's deflate hook: returns a malloc'ed zlib stream (stb frees it with
// STBIW_FREE = free), or nullptr on failure. Must not throw (called from C-style code).
unsigned char* zlibCompress(unsigned char* data, int dataLen, int* outLen, int /*quality*/) {
  z_stream zs{};
  if (deflateInit2(&zs, kZlibLevel, Z_DEFLATED, 15, 8, kZlibStrategy) != Z_OK) return nullptr;
  const uLong bound = deflateBound(&zs, static_cast<uLong>(dataLen));
  auto* out = static_cast<unsigned char*>(std::malloc(bound));
  if (out == nullptr) {
    deflateEnd(&zs);
    return nullptr;
  }
  zs.next_in = data;
  zs.avail_in = static_cast<uInt>(dataLen);
  zs.next_out = out;
  zs.avail_out = static_cast<uInt>(bound);
  const int rc = deflate(&zs, Z_FINISH);
  const uLong total = zs.total_out;
  deflateEnd(&zs);
  if (rc != Z_STREAM_END || total > static_cast<uLong>(INT_MAX)) {
    std::free(out);
    return nullptr;
  }
  *outLen = static_cast<int>(total);
  return out;
}

}  // namespace

#define STBIW_ZLIB_COMPRESS zlibCompress
#define STBIW_CRC32(buffer, len) static_cast<unsigned int>(crc32(0, buffer, static_cast<uInt>(len)))
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO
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
#include <stb/stb_image_write.h>
#pragma GCC diagnostic pop

namespace partsim {

namespace {

// stbi_write_force_png_filter is a global read by every encode: set it once, before the
// first encode, from whichever thread gets here first; afterwards it is only read.
void configureStbOnce() {
  static std::once_flag once;
  std::call_once(once, [] { stbi_write_force_png_filter = kPngFilter; });
}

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

std::vector<std::uint8_t> encodePng(const Image& img) {
  checkImage(img);
  configureStbOnce();
  const std::size_t n = static_cast<std::size_t>(img.width) * img.height;
  std::vector<std::uint8_t> rgb(n * 3);
  const std::uint8_t* src = img.rgba.data();
  std::uint8_t* dst = rgb.data();
  for (std::size_t i = 0; i < n; ++i, src += 4, dst += 3) {
    dst[0] = src[0];
    dst[1] = src[1];
    dst[2] = src[2];
  }
  int len = 0;
  unsigned char* png =
      stbi_write_png_to_mem(rgb.data(), img.width * 3, img.width, img.height, 3, &len);
  if (png == nullptr) throw RunError("cannot encode PNG: out of memory or deflate failed");
  std::vector<std::uint8_t> out(png, png + len);
  STBIW_FREE(png);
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
