// image_diff.h — compares two images the way `partsim diff` reports it:
// PSNR over RGB (dB, +inf when identical), RMSE (0-255 scale), the largest channel
// difference, and how many pixels differ by more than a threshold in some channel.
#pragma once

#include <cstddef>
#include <string>

#include "core/image.h"

namespace partsim {

struct DiffMetrics {
  double psnr = 0.0;          // dB; std::numeric_limits<double>::infinity() when identical
  double rmse = 0.0;          // root-mean-square over R,G,B of all pixels, 0..255
  int maxDiff = 0;            // largest |a-b| over R,G,B, 0..255
  std::size_t differing = 0;  // pixels whose largest channel difference > threshold
  std::size_t pixels = 0;
};

// Alpha is ignored. A negative threshold counts every pixel as differing.
// Throws InputError if sizes differ.
DiffMetrics compareImages(const Image& a, const Image& b, int threshold);

// A picture of where they differ (same size, opaque): A as a darkened grey (r = g = b <= 77),
// with each differing pixel in pure red (g = b = 0), r from 128 (difference just over the
// threshold) up to 255 (difference 255) — brighter the larger the difference.
// Throws InputError if sizes differ.
Image diffImage(const Image& a, const Image& b, int threshold);

// "psnr=41.23 rmse=0.872 max=17 differing=12 pixels=19200"
std::string formatMetrics(const DiffMetrics& m);

}  // namespace partsim
