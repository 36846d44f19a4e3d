#include "io/contact_sheet.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"

namespace partsim {

namespace {

bool validImage(const Image& img) {
  return img.width > 0 && img.height > 0 &&
         img.rgba.size() == static_cast<std::size_t>(img.width) * img.height * 4;
}

// For one axis: the source pixels each output pixel covers and how much of each.
struct Tap {
  int first = 0;
  std::vector<double> weights;  // sum to 1
};

std::vector<Tap> boxTaps(int srcSize, int dstSize) {
  std::vector<Tap> taps(static_cast<std::size_t>(dstSize));
  const double scale = static_cast<double>(srcSize) / dstSize;  // source pixels per output
  for (int i = 0; i < dstSize; ++i) {
    const double lo = i * scale, hi = (i + 1) * scale;
    Tap& t = taps[static_cast<std::size_t>(i)];
    t.first = std::min(static_cast<int>(std::floor(lo)), srcSize - 1);
    const int last = std::min(static_cast<int>(std::ceil(hi)) - 1, srcSize - 1);
    for (int s = t.first; s <= last; ++s) {
      const double w = std::min(hi, s + 1.0) - std::max(lo, static_cast<double>(s));
      t.weights.push_back(std::max(w, 0.0) / scale);
    }
  }
  return taps;
}

void blit(Image& dst, const Image& src, int x0, int y0) {
  for (int y = 0; y < src.height; ++y) {
    const int dy = y0 + y;
    if (dy < 0 || dy >= dst.height) continue;
    for (int x = 0; x < src.width; ++x) {
      const int dx = x0 + x;
      if (dx < 0 || dx >= dst.width) continue;
      const std::uint8_t* s = src.pixel(x, y);
      std::uint8_t* d = dst.pixel(dx, dy);
      d[0] = s[0], d[1] = s[1], d[2] = s[2], d[3] = 255;
    }
  }
}

}  // namespace

Image resizeBox(const Image& src, int width, int height) {
  if (!validImage(src)) throw InputError("resize: empty or malformed image");
  if (width <= 0 || height <= 0)
    throw InputError("resize: invalid size " + std::to_string(width) + "x" +
                     std::to_string(height));
  if (width == src.width && height == src.height) return src;
  const std::vector<Tap> tx = boxTaps(src.width, width), ty = boxTaps(src.height, height);
  Image out(width, height);
  std::vector<double> row(static_cast<std::size_t>(src.width) * 4);
  for (int y = 0; y < height; ++y) {
    // Vertical pass into one row of doubles, then horizontal.
    std::fill(row.begin(), row.end(), 0.0);
    const Tap& vy = ty[static_cast<std::size_t>(y)];
    for (std::size_t k = 0; k < vy.weights.size(); ++k) {
      const std::uint8_t* s = src.pixel(0, vy.first + static_cast<int>(k));
      const double w = vy.weights[k];
      for (std::size_t i = 0; i < row.size(); ++i) row[i] += w * s[i];
    }
    for (int x = 0; x < width; ++x) {
      const Tap& vx = tx[static_cast<std::size_t>(x)];
      double acc[4] = {0, 0, 0, 0};
      for (std::size_t k = 0; k < vx.weights.size(); ++k) {
        const double* p = &row[(static_cast<std::size_t>(vx.first) + k) * 4];
        for (int c = 0; c < 4; ++c) acc[c] += vx.weights[k] * p[c];
      }
      std::uint8_t* d = out.pixel(x, y);
      for (int c = 0; c < 4; ++c)
        d[c] = static_cast<std::uint8_t>(std::clamp(std::lround(acc[c]), 0L, 255L));
    }
  }
  return out;
}

Image makeContactSheet(const std::vector<Image>& images, int columns, int cellWidth,
                       const std::vector<std::string>& labels) {
  if (columns < 1 || cellWidth < 1)
    throw InputError("contact sheet: columns and cell width must be at least 1");
  const auto first = std::find_if(images.begin(), images.end(), validImage);
  if (first == images.end()) throw InputError("contact sheet: no images");
  const int cellHeight = std::max(1, static_cast<int>(std::lround(static_cast<double>(cellWidth) *
                                                                  first->height / first->width)));
  const bool labelled =
      std::any_of(labels.begin(), labels.end(), [](const std::string& l) { return !l.empty(); });
  const int labelH = labelled ? kSheetLabelHeight : 0;
  const int n = static_cast<int>(images.size());
  const int cols = std::min(columns, n);
  const int rows = (n + cols - 1) / cols;
  Image sheet(cols * cellWidth + (cols + 1) * kSheetGap,
              rows * (labelH + cellHeight) + (rows + 1) * kSheetGap);
  fillRect(sheet, {0, 0, sheet.width, sheet.height}, kSheetBackground);

  for (int i = 0; i < n; ++i) {
    const int cx = kSheetGap + (i % cols) * (cellWidth + kSheetGap);
    const int cy = kSheetGap + (i / cols) * (labelH + cellHeight + kSheetGap);
    const Image& img = images[static_cast<std::size_t>(i)];
    if (validImage(img)) {
      // Fit inside the cell, keeping the aspect ratio.
      const double s = std::min(static_cast<double>(cellWidth) / img.width,
                                static_cast<double>(cellHeight) / img.height);
      const int w = std::clamp(static_cast<int>(std::lround(img.width * s)), 1, cellWidth);
      const int h = std::clamp(static_cast<int>(std::lround(img.height * s)), 1, cellHeight);
      blit(sheet, resizeBox(img, w, h), cx + (cellWidth - w) / 2,
           cy + labelH + (cellHeight - h) / 2);
    }
    if (labelled && static_cast<std::size_t>(i) < labels.size()) {
      std::string label = asciiOnly(labels[static_cast<std::size_t>(i)]);
      while (!label.empty() && textWidth(label) > cellWidth) label.pop_back();
      // Clip to the label strip: draw into a strip image, then copy it.
      Image strip(cellWidth, labelH);
      fillRect(strip, {0, 0, strip.width, strip.height}, kSheetBackground);
      drawText(strip, 1, 2, label, kSheetLabelColor);
      blit(sheet, strip, cx, cy);
    }
  }
  return sheet;
}

}  // namespace partsim
