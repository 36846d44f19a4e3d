// image_ssim.h — the structural similarity index (SSIM) of two images, the perceptual metric
// of `partsim diff --min-ssim`: Wang, Bovik, Sheikh, Simoncelli, "Image quality assessment:
// from error visibility to structural similarity", IEEE TIP 13(4), 2004, eq. (13), with their
// 11x11 Gaussian window (sigma 1.5) and K1 = 0.01, K2 = 0.03, on the Rec. 601 luma of RGB.
#pragma once

#include <vector>

#include "core/image.h"

namespace partsim {

struct SsimStats {
  double mean = 1.0;  // mean SSIM over all pixels (eq. (17)'s MSSIM); 1 when identical
  double low = 1.0;   // the SSIM value below which `percentile` % of the pixels lie
};

// The SSIM map: one value per pixel, in [-1, 1] (1: the window around it is identical).
// Windows are clipped at the borders (the Gaussian weights renormalised), so every pixel has
// a value and a difference at the edge of the frame counts like one inside.
// Throws InputError if the sizes differ.
std::vector<double> ssimMap(const Image& a, const Image& b);

// Mean and low percentile of the map; percentile in [0, 100] (0: the minimum).
SsimStats ssimStats(const Image& a, const Image& b, double percentile);

}  // namespace partsim
