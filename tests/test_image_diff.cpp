// image_diff: metrics against analytically known values, threshold semantics, the diff
// picture, and the one-line format of `partsim diff`.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/error.h"
#include "io/image_diff.h"

namespace partsim {
namespace {

Image solid(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b, std::uint8_t a = 255) {
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      p[0] = r;
      p[1] = g;
      p[2] = b;
      p[3] = a;
    }
  return img;
}

// A non-uniform image, so that errors in indexing would show.
Image pattern(int w, int h) {
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      p[0] = static_cast<std::uint8_t>(40 + (x * 7 + y * 3) % 150);
      p[1] = static_cast<std::uint8_t>(30 + (x * 5 + y * 11) % 160);
      p[2] = static_cast<std::uint8_t>(20 + (x * 13 + y) % 170);
      p[3] = 255;
    }
  return img;
}

TEST(ImageDiff, IdenticalImagesHaveInfinitePsnrAndZeroError) {
  const Image a = pattern(160, 120);
  const DiffMetrics m = compareImages(a, a, 0);
  EXPECT_TRUE(std::isinf(m.psnr));
  EXPECT_GT(m.psnr, 0.0);
  EXPECT_EQ(m.rmse, 0.0);
  EXPECT_EQ(m.maxDiff, 0);
  EXPECT_EQ(m.differing, 0u);
  EXPECT_EQ(m.pixels, 160u * 120u);
  EXPECT_EQ(formatMetrics(m), "psnr=inf rmse=0.000 max=0 differing=0 pixels=19200");
}

TEST(ImageDiff, OneChannelOfOnePixelOff) {
  const int w = 160, h = 120;
  const double n = w * h;
  const Image a = pattern(w, h);
  for (int channel = 0; channel < 3; ++channel) {
    for (int d : {1, 17, 100}) {
      Image b = a;
      b.pixel(37, 81)[channel] = static_cast<std::uint8_t>(b.pixel(37, 81)[channel] + d);
      const DiffMetrics m = compareImages(a, b, 0);
      const double mse = double(d) * d / (3.0 * n);
      EXPECT_NEAR(m.rmse, std::sqrt(mse), 1e-9) << "channel " << channel << " d " << d;
      EXPECT_NEAR(m.psnr, 10.0 * std::log10(255.0 * 255.0 / mse), 1e-9);
      EXPECT_EQ(m.maxDiff, d);
      EXPECT_EQ(m.differing, 1u);
      EXPECT_EQ(m.pixels, static_cast<std::size_t>(n));
      // Symmetric.
      const DiffMetrics r = compareImages(b, a, 0);
      EXPECT_EQ(r.rmse, m.rmse);
      EXPECT_EQ(r.maxDiff, m.maxDiff);
    }
  }
}

TEST(ImageDiff, UniformOffsetEverywhere) {
  for (int d : {1, 3, 10, 64, 255}) {
    const Image a = solid(33, 17, 0, 0, 0);
    const Image b = solid(33, 17, static_cast<std::uint8_t>(d), static_cast<std::uint8_t>(d),
                          static_cast<std::uint8_t>(d));
    const DiffMetrics m = compareImages(a, b, 0);
    EXPECT_NEAR(m.rmse, d, 1e-9);
    EXPECT_NEAR(m.psnr, 20.0 * std::log10(255.0 / d), 1e-9);
    EXPECT_EQ(m.maxDiff, d);
    EXPECT_EQ(m.differing, 33u * 17u);
  }
  // Maximal difference: psnr exactly 0 dB.
  EXPECT_NEAR(compareImages(solid(4, 4, 0, 0, 0), solid(4, 4, 255, 255, 255), 0).psnr, 0.0, 1e-12);
}

TEST(ImageDiff, AlphaIsIgnored) {
  const Image a = solid(8, 8, 10, 20, 30, 255);
  const Image b = solid(8, 8, 10, 20, 30, 0);
  const DiffMetrics m = compareImages(a, b, 0);
  EXPECT_TRUE(std::isinf(m.psnr));
  EXPECT_EQ(m.maxDiff, 0);
  EXPECT_EQ(m.differing, 0u);
}

TEST(ImageDiff, DifferingCountsPixelsAboveTheThresholdByTheirLargestChannel) {
  const Image a = solid(10, 1, 100, 100, 100);
  Image b = a;
  // Pixel x differs by x in one channel (rotating), 0..9.
  for (int x = 0; x < 10; ++x) b.pixel(x, 0)[x % 3] = static_cast<std::uint8_t>(100 + x);
  // Pixel 9 also differs by 2 in another channel: its largest difference stays 9.
  b.pixel(9, 0)[1] = 98;
  for (int t = -1; t <= 10; ++t) {
    const DiffMetrics m = compareImages(a, b, t);
    // Pixels with difference > t: differences are 0..9, strictly greater.
    const std::size_t expected = t < 0 ? 10u : static_cast<std::size_t>(std::max(0, 9 - t));
    EXPECT_EQ(m.differing, expected) << "threshold " << t;
    EXPECT_EQ(m.maxDiff, 9);
  }
}

TEST(ImageDiff, SizeMismatchIsAnInputError) {
  const Image a = solid(16, 16, 1, 2, 3);
  const Image b = solid(16, 15, 1, 2, 3);
  const Image c = solid(15, 16, 1, 2, 3);
  EXPECT_THROW(compareImages(a, b, 0), InputError);
  EXPECT_THROW(compareImages(a, c, 0), InputError);
  EXPECT_THROW(diffImage(a, b, 0), InputError);
  try {
    compareImages(a, b, 0);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("16x16"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("16x15"), std::string::npos) << e.what();
    EXPECT_EQ(e.exitCode(), kExitBadInput);
  }
}

TEST(ImageDiff, DiffImageMarksOnlyTheDifferingPixelsRed) {
  const Image a = pattern(20, 10);
  Image b = a;
  b.pixel(3, 4)[2] = static_cast<std::uint8_t>(b.pixel(3, 4)[2] + 50);   // big
  b.pixel(12, 7)[0] = static_cast<std::uint8_t>(b.pixel(12, 7)[0] + 5);  // small
  b.pixel(15, 2)[1] = static_cast<std::uint8_t>(b.pixel(15, 2)[1] + 2);  // within threshold
  const Image d = diffImage(a, b, 2);
  ASSERT_EQ(d.width, 20);
  ASSERT_EQ(d.height, 10);
  ASSERT_EQ(d.rgba.size(), 20u * 10u * 4u);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x) {
      const std::uint8_t* p = d.pixel(x, y);
      EXPECT_EQ(p[3], 255);
      const bool marked = (x == 3 && y == 4) || (x == 12 && y == 7);
      if (marked) {
        EXPECT_GE(p[0], 128) << x << "," << y;
        EXPECT_EQ(p[1], 0);
        EXPECT_EQ(p[2], 0);
      } else {
        // A dim grey copy of A: never red.
        EXPECT_EQ(p[0], p[1]) << x << "," << y;
        EXPECT_EQ(p[1], p[2]);
        EXPECT_LT(p[0], 128);
      }
    }
  // Brighter red for the larger difference.
  EXPECT_GT(d.pixel(3, 4)[0], d.pixel(12, 7)[0]);
  // The backdrop follows A: a brighter A pixel gives a brighter grey.
  const Image dark = diffImage(solid(2, 2, 20, 20, 20), solid(2, 2, 20, 20, 20), 0);
  const Image light = diffImage(solid(2, 2, 220, 220, 220), solid(2, 2, 220, 220, 220), 0);
  EXPECT_LT(dark.pixel(0, 0)[0], light.pixel(0, 0)[0]);
}

TEST(ImageDiff, FormatUsesTwoDecimalsForPsnrAndThreeForRmse) {
  DiffMetrics m;
  m.psnr = 41.2345;
  m.rmse = 0.87249;
  m.maxDiff = 17;
  m.differing = 12;
  m.pixels = 19200;
  EXPECT_EQ(formatMetrics(m), "psnr=41.23 rmse=0.872 max=17 differing=12 pixels=19200");
  m.psnr = std::numeric_limits<double>::infinity();
  m.rmse = 0.0;
  EXPECT_EQ(formatMetrics(m).substr(0, 9), "psnr=inf ");
}

}  // namespace
}  // namespace partsim
