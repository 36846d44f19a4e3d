#include "io/contact_sheet.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wold-style-cast"
#include <stb/stb_easy_font.h>
#pragma GCC diagnostic pop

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

std::string asciiOnly(const std::string& text) {
  std::string s = text;
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  return s;
}

void fill(Image& img, int x0, int y0, int w, int h, const std::array<std::uint8_t, 3>& rgb) {
  const int x1 = std::min(img.width, x0 + w), y1 = std::min(img.height, y0 + h);
  for (int y = std::max(0, y0); y < y1; ++y)
    for (int x = std::max(0, x0); x < x1; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      p[0] = rgb[0], p[1] = rgb[1], p[2] = rgb[2], p[3] = 255;
    }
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

int textWidth(const std::string& text) {
  std::string s = asciiOnly(text);
  return stb_easy_font_width(s.data());
}

void drawText(Image& img, int x, int y, const std::string& text,
              const std::array<std::uint8_t, 3>& rgb, int scale) {
  if (text.empty() || !validImage(img)) return;
  scale = std::max(scale, 1);
  std::string s = asciiOnly(text);
  struct Vertex {
    float x, y, z;
    unsigned char color[4];
  };
  static_assert(sizeof(Vertex) == 16);
  std::vector<Vertex> quads(s.size() * 80 + 64);  // ~270 bytes (17 vertices) per character
  const int n = stb_easy_font_print(0.0f, 0.0f, s.data(), nullptr, quads.data(),
                                    static_cast<int>(quads.size() * sizeof(Vertex)));
  for (int q = 0; q < n; ++q) {
    const Vertex* v = &quads[static_cast<std::size_t>(q) * 4];
    float minX = v[0].x, maxX = v[0].x, minY = v[0].y, maxY = v[0].y;
    for (int k = 1; k < 4; ++k) {
      minX = std::min(minX, v[k].x), maxX = std::max(maxX, v[k].x);
      minY = std::min(minY, v[k].y), maxY = std::max(maxY, v[k].y);
    }
    const int x0 = x + static_cast<int>(std::lround(minX * static_cast<float>(scale)));
    const int x1 = x + static_cast<int>(std::lround(maxX * static_cast<float>(scale)));
    const int y0 = y + static_cast<int>(std::lround(minY * static_cast<float>(scale)));
    const int y1 = y + static_cast<int>(std::lround(maxY * static_cast<float>(scale)));
    fill(img, x0, y0, x1 - x0, y1 - y0, rgb);
  }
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
  fill(sheet, 0, 0, sheet.width, sheet.height, kSheetBackground);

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
      fill(strip, 0, 0, strip.width, strip.height, kSheetBackground);
      drawText(strip, 1, 2, label, kSheetLabelColor);
      blit(sheet, strip, cx, cy);
    }
  }
  return sheet;
}

}  // namespace partsim
