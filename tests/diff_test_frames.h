// diff_test_frames.h — small frames for the tests of `partsim diff` (test_diff_dirs.cpp,
// test_diff_ci.cpp): a smooth 40x30 picture that differs from frame to frame, and the frame
// file names render writes.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "core/image.h"

namespace difftest {

constexpr int kW = 40, kH = 30;

inline partsim::Image frameImage(int k) {
  partsim::Image img(kW, kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      p[0] = static_cast<std::uint8_t>(x * 6);
      p[1] = static_cast<std::uint8_t>(y * 8);
      p[2] = static_cast<std::uint8_t>(40 * k);
      p[3] = 255;
    }
  return img;
}

}  // namespace difftest
