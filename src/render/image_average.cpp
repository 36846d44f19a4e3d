// image_average.cpp — per-channel float sums and one rounding division.
#include "render/image_average.h"

#include <cmath>
#include <string>

#include "core/error.h"

namespace partsim {

void ImageAverage::clear() {
  sum_.clear();
  width_ = height_ = count_ = 0;
}

void ImageAverage::add(const Image& img) {
  if (count_ == 0) {
    width_ = img.width;
    height_ = img.height;
    sum_.assign(img.rgba.size(), 0.0f);
  } else if (img.width != width_ || img.height != height_ || img.rgba.size() != sum_.size()) {
    throw RunError("motion blur: a sub-frame of " + std::to_string(img.width) + "x" +
                   std::to_string(img.height) + " among ones of " + std::to_string(width_) + "x" +
                   std::to_string(height_));
  }
  for (std::size_t i = 0; i < sum_.size(); ++i) sum_[i] += static_cast<float>(img.rgba[i]);
  ++count_;
}

void ImageAverage::result(Image& out) const {
  if (count_ == 0) throw RunError("motion blur: no sub-frame to average");
  out.width = width_;
  out.height = height_;
  out.rgba.resize(sum_.size());
  const float n = static_cast<float>(count_);
  for (std::size_t i = 0; i < sum_.size(); ++i)
    out.rgba[i] = static_cast<std::uint8_t>(std::lround(sum_[i] / n));
}

}  // namespace partsim
