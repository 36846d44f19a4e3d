#include "io/image_diff.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "core/error.h"

namespace partsim {

namespace {

void checkSameSize(const Image& a, const Image& b) {
  auto valid = [](const Image& img) {
    return img.width >= 0 && img.height >= 0 &&
           img.rgba.size() == static_cast<std::size_t>(img.width) * img.height * 4;
  };
  if (!valid(a) || !valid(b)) throw InputError("cannot compare images: malformed image buffer");
  if (a.width != b.width || a.height != b.height) {
    throw InputError("cannot compare images of different sizes: " + std::to_string(a.width) + "x" +
                     std::to_string(a.height) + " vs " + std::to_string(b.width) + "x" +
                     std::to_string(b.height));
  }
}

int maxChannelDiff(const std::uint8_t* p, const std::uint8_t* q) {
  const int dr = std::abs(int{p[0]} - int{q[0]});
  const int dg = std::abs(int{p[1]} - int{q[1]});
  const int db = std::abs(int{p[2]} - int{q[2]});
  return std::max(dr, std::max(dg, db));
}

// Whether channel c of `v` lies in [min - t, max + t] of that channel over the 3x3
// neighbourhood of (x, y) in `img` (clipped at the borders).
bool explainedByNeighbourhood(const std::uint8_t* v, const Image& img, int x, int y, int t) {
  for (int c = 0; c < 3; ++c) {
    int lo = 255, hi = 0;
    for (int yy = std::max(0, y - 1); yy <= std::min(img.height - 1, y + 1); ++yy)
      for (int xx = std::max(0, x - 1); xx <= std::min(img.width - 1, x + 1); ++xx) {
        const int n = img.rgba[(static_cast<std::size_t>(yy) * img.width + xx) * 4 + c];
        lo = std::min(lo, n);
        hi = std::max(hi, n);
      }
    if (int{v[c]} < lo - t || int{v[c]} > hi + t) return false;
  }
  return true;
}

// Whether pixel i = (x, y) differs under the rule (DiffRule in image_diff.h).
bool pixelDiffers(const Image& a, const Image& b, std::size_t i, const DiffRule& rule) {
  const std::uint8_t* p = a.rgba.data() + i * 4;
  const std::uint8_t* q = b.rgba.data() + i * 4;
  if (maxChannelDiff(p, q) <= rule.threshold) return false;
  if (!rule.aaTolerant) return true;
  const int x = static_cast<int>(i % static_cast<std::size_t>(a.width));
  const int y = static_cast<int>(i / static_cast<std::size_t>(a.width));
  return !(explainedByNeighbourhood(p, b, x, y, rule.threshold) &&
           explainedByNeighbourhood(q, a, x, y, rule.threshold));
}

}  // namespace

DiffMetrics compareImages(const Image& a, const Image& b, const DiffRule& rule) {
  checkSameSize(a, b);
  DiffMetrics m;
  m.pixels = static_cast<std::size_t>(a.width) * a.height;
  std::uint64_t sumSq = 0;  // <= 3 * 255^2 * pixels: fits for any image that fits in memory
  const std::uint8_t* p = a.rgba.data();
  const std::uint8_t* q = b.rgba.data();
  for (std::size_t i = 0; i < m.pixels; ++i, p += 4, q += 4) {
    int pixelMax = 0;
    for (int c = 0; c < 3; ++c) {
      const int d = std::abs(int{p[c]} - int{q[c]});
      sumSq += static_cast<std::uint64_t>(d * d);
      pixelMax = std::max(pixelMax, d);
    }
    m.maxDiff = std::max(m.maxDiff, pixelMax);
    if (pixelMax > rule.threshold && pixelDiffers(a, b, i, rule)) ++m.differing;
  }
  if (sumSq == 0) {
    m.psnr = std::numeric_limits<double>::infinity();
    m.rmse = 0.0;
  } else {
    const double mse = static_cast<double>(sumSq) / (3.0 * static_cast<double>(m.pixels));
    m.psnr = 10.0 * std::log10(255.0 * 255.0 / mse);
    m.rmse = std::sqrt(mse);
  }
  return m;
}

Image diffImage(const Image& a, const Image& b, const DiffRule& rule) {
  checkSameSize(a, b);
  Image out(a.width, a.height);
  const std::size_t n = static_cast<std::size_t>(a.width) * a.height;
  const std::uint8_t* p = a.rgba.data();
  const std::uint8_t* q = b.rgba.data();
  std::uint8_t* o = out.rgba.data();
  for (std::size_t i = 0; i < n; ++i, p += 4, q += 4, o += 4) {
    const int d = maxChannelDiff(p, q);
    if (d > rule.threshold && pixelDiffers(a, b, i, rule)) {
      // 128 .. 255, growing with the difference.
      o[0] = static_cast<std::uint8_t>(128 + (127 * d + 127) / 255);
      o[1] = 0;
      o[2] = 0;
    } else {
      // Rec. 601 luma of A, scaled to 30 %: a dim grey backdrop (at most 77).
      const int luma = (299 * p[0] + 587 * p[1] + 114 * p[2]) / 1000;
      const auto g = static_cast<std::uint8_t>(luma * 3 / 10);
      o[0] = o[1] = o[2] = g;
    }
    o[3] = 255;
  }
  return out;
}

std::string formatMetrics(const DiffMetrics& m) {
  char psnr[32];
  if (std::isinf(m.psnr)) {
    std::snprintf(psnr, sizeof psnr, "inf");
  } else {
    std::snprintf(psnr, sizeof psnr, "%.2f", m.psnr);
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "psnr=%s rmse=%.3f max=%d differing=%zu pixels=%zu", psnr, m.rmse,
                m.maxDiff, m.differing, m.pixels);
  return buf;
}

}  // namespace partsim
