// contact_sheet.h — a grid of images ("contact sheet") for reviewing a render or a diff at a
// glance: each image is box-filtered to fit its cell, with an optional one-line label above
// it drawn with stb_easy_font (ASCII). Used by `partsim diff DIR_A DIR_B` (rows of A, B,
// difference) and `partsim gallery` (evenly spaced frames of a scene).
//
// Layout, in pixels (`cols` = min(columns, images), `rows` = ceil(images / cols)):
//   cell height  = round(cellWidth * h / w) of the first non-empty image
//   label strip  = kSheetLabelHeight above every cell if any label is non-empty, else 0
//   sheet width  = cols * cellWidth + (cols + 1) * kSheetGap
//   sheet height = rows * (label strip + cell height) + (rows + 1) * kSheetGap
// Each image keeps its aspect ratio, centred in its cell; an empty Image leaves the cell blank.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "io/image_draw.h"  // textWidth, drawText

namespace partsim {

inline constexpr int kSheetGap = 4;           // around and between the cells
inline constexpr int kSheetLabelHeight = 12;  // label strip above each cell (when labelled)
inline constexpr std::array<std::uint8_t, 3> kSheetBackground{24, 24, 28};
inline constexpr std::array<std::uint8_t, 3> kSheetLabelColor{220, 220, 220};

// Resamples `src` to width x height with an area-averaging box filter (each output pixel is
// the coverage-weighted mean of the source pixels under it): exact for any scale factor,
// down or up. Throws InputError on an empty source or a non-positive size.
Image resizeBox(const Image& src, int width, int height);

// The grid described above. `labels` may be empty or shorter than `images` (missing labels
// are blank); a label too wide for its cell is cut. Throws InputError if `images` is empty
// or all empty, or columns or cellWidth < 1.
Image makeContactSheet(const std::vector<Image>& images, int columns, int cellWidth,
                       const std::vector<std::string>& labels = {});

}  // namespace partsim
