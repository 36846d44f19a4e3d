// image_average.h — the mean of several images of one size: every channel summed in float
// (exact: at most 16 x 255 per value) and divided and rounded once, so the result depends on
// nothing but the images. Motion blur averages an output frame's sub-frames with it
// ([render] motion_blur); the mean of one image, or of copies of one, is that image bit for bit.
// Usage: ImageAverage avg; avg.add(a); avg.add(b); avg.result(out);
#pragma once

#include <vector>

#include "core/image.h"

namespace partsim {

class ImageAverage {
 public:
  void clear();
  // The first image fixes the size; a later one of another size throws RunError.
  void add(const Image& img);
  // out = round(sum / count) per channel (alpha too); count() must be > 0.
  void result(Image& out) const;
  int count() const { return count_; }

 private:
  std::vector<float> sum_;
  int width_ = 0, height_ = 0, count_ = 0;
};

}  // namespace partsim
