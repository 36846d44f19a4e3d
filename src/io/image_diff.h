// image_diff.h — compares two images the way `partsim diff` reports it:
// PSNR over RGB (dB, +inf when identical), RMSE (0-255 scale), the largest channel
// difference, and how many pixels differ by more than a threshold in some channel.
// The count has two rules: exact (each pixel against the same pixel of the other image) and
// anti-aliasing tolerant (each pixel against the other image's 3x3 neighbourhood; see
// DiffRule). SSIM, the perceptual metric, is in io/image_ssim.h.
#pragma once

#include <cstddef>
#include <string>

#include "core/image.h"

namespace partsim {

struct DiffMetrics {
  double psnr = 0.0;          // dB; std::numeric_limits<double>::infinity() when identical
  double rmse = 0.0;          // root-mean-square over R,G,B of all pixels, 0..255
  int maxDiff = 0;            // largest |a-b| over R,G,B, 0..255
  std::size_t differing = 0;  // pixels that differ under the DiffRule
  std::size_t pixels = 0;
};

// When a pixel "differs".
//   exact (aaTolerant = false): its largest channel difference |A(p) - B(p)| > threshold.
//   anti-aliasing tolerant: it differs only if A(p) or B(p) is not explained by the other
//   image within one pixel, where "explained" means: every channel of A(p) lies in
//   [min - threshold, max + threshold] of that channel over B's 3x3 neighbourhood of p (and
//   the same with A and B swapped). A match within one pixel (as in pixelmatch or Diligent's
//   image comparison) is explained, and so is a blend of neighbouring colours, which is what
//   an edge rasterised a fraction of a pixel away (another GL stack's coverage or rounding)
//   gives. Content moved by two pixels or more is not explained at its edges and still counts.
struct DiffRule {
  int threshold = 2;  // negative: every pixel differs under the exact rule
  bool aaTolerant = false;
};

// Alpha is ignored. Throws InputError if sizes differ.
DiffMetrics compareImages(const Image& a, const Image& b, const DiffRule& rule);
inline DiffMetrics compareImages(const Image& a, const Image& b, int threshold) {
  return compareImages(a, b, DiffRule{threshold, false});
}

// A picture of where they differ (same size, opaque): A as a darkened grey (r = g = b <= 77),
// with each differing pixel (under the rule) in pure red (g = b = 0), r from 128 (difference
// just over the threshold) up to 255 (difference 255) — brighter the larger the difference.
// Throws InputError if sizes differ.
Image diffImage(const Image& a, const Image& b, const DiffRule& rule);
inline Image diffImage(const Image& a, const Image& b, int threshold) {
  return diffImage(a, b, DiffRule{threshold, false});
}

// "psnr=41.23 rmse=0.872 max=17 differing=12 pixels=19200"
std::string formatMetrics(const DiffMetrics& m);

}  // namespace partsim
