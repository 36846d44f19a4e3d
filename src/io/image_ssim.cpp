#include "io/image_ssim.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <string>

#include "core/error.h"

namespace partsim {

namespace {

constexpr int kRadius = 5;  // 11x11 window
constexpr double kSigma = 1.5;
constexpr double kC1 = (0.01 * 255.0) * (0.01 * 255.0);  // (K1 L)^2, L = 255
constexpr double kC2 = (0.03 * 255.0) * (0.03 * 255.0);  // (K2 L)^2

std::vector<double> luma(const Image& img) {
  std::vector<double> y(static_cast<std::size_t>(img.width) * img.height);
  for (std::size_t i = 0; i < y.size(); ++i) {
    const std::uint8_t* p = img.rgba.data() + i * 4;
    y[i] = 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
  }
  return y;
}

std::array<double, 2 * kRadius + 1> gaussianWeights() {
  std::array<double, 2 * kRadius + 1> w{};
  for (int k = -kRadius; k <= kRadius; ++k)
    w[static_cast<std::size_t>(k + kRadius)] = std::exp(-0.5 * k * k / (kSigma * kSigma));
  return w;
}

// Gaussian-weighted mean of `v` around each pixel, separable (rows, then columns), the weights
// of the window's part inside the image renormalised to 1.
std::vector<double> blur(const std::vector<double>& v, int w, int h) {
  static const auto weights = gaussianWeights();
  auto pass = [&](const std::vector<double>& in, bool alongX) {
    std::vector<double> out(in.size());
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        double sum = 0.0, wsum = 0.0;
        for (int k = -kRadius; k <= kRadius; ++k) {
          const int xx = alongX ? x + k : x, yy = alongX ? y : y + k;
          if (xx < 0 || xx >= w || yy < 0 || yy >= h) continue;
          const double wk = weights[static_cast<std::size_t>(k + kRadius)];
          sum += wk * in[static_cast<std::size_t>(yy) * w + xx];
          wsum += wk;
        }
        out[static_cast<std::size_t>(y) * w + x] = sum / wsum;
      }
    return out;
  };
  return pass(pass(v, true), false);
}

std::vector<double> product(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> p(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) p[i] = a[i] * b[i];
  return p;
}

}  // namespace

std::vector<double> ssimMap(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height)
    throw InputError("cannot compare images of different sizes: " + std::to_string(a.width) + "x" +
                     std::to_string(a.height) + " vs " + std::to_string(b.width) + "x" +
                     std::to_string(b.height));
  const int w = a.width, h = a.height;
  const std::vector<double> ya = luma(a), yb = luma(b);
  const std::vector<double> muA = blur(ya, w, h), muB = blur(yb, w, h);
  const std::vector<double> aa = blur(product(ya, ya), w, h);
  const std::vector<double> bb = blur(product(yb, yb), w, h);
  const std::vector<double> ab = blur(product(ya, yb), w, h);
  std::vector<double> map(ya.size());
  for (std::size_t i = 0; i < map.size(); ++i) {
    const double varA = aa[i] - muA[i] * muA[i], varB = bb[i] - muB[i] * muB[i];
    const double cov = ab[i] - muA[i] * muB[i];
    map[i] = ((2.0 * muA[i] * muB[i] + kC1) * (2.0 * cov + kC2)) /
             ((muA[i] * muA[i] + muB[i] * muB[i] + kC1) * (varA + varB + kC2));
  }
  return map;
}

SsimStats ssimStats(const Image& a, const Image& b, double percentile) {
  std::vector<double> map = ssimMap(a, b);
  SsimStats s;
  if (map.empty()) return s;
  s.mean = std::accumulate(map.begin(), map.end(), 0.0) / static_cast<double>(map.size());
  const double p = std::clamp(percentile, 0.0, 100.0) / 100.0;
  const auto k = static_cast<std::size_t>(std::floor(p * static_cast<double>(map.size() - 1)));
  std::nth_element(map.begin(), map.begin() + static_cast<std::ptrdiff_t>(k), map.end());
  s.low = map[k];
  return s;
}

}  // namespace partsim
