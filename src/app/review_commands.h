// review_commands.h — the subcommands for reviewing renders: `diff` on two folders of frames
// (per-frame table, summary, contact sheet of the worst frames) and `gallery` (renders scenes
// into an HTML page with videos and contact sheets). The two-image `diff` is in commands.h.
#pragma once

#include <string>
#include <vector>

#include "app/commands.h"
#include "io/image_diff.h"

namespace partsim {

struct DiffSheetOptions {
  std::string path;        // "" = kDefaultDiffSheet in the current folder (written only when
                           // a frame failed, unless --sheet or --sheet-rows asks for it)
  int rows = 6;            // worst frames shown; 0 = no sheet
  bool rowsGiven = false;  // --sheet-rows was on the command line
};
inline constexpr const char* kDefaultDiffSheet = "diff_sheet.png";
inline constexpr int kDiffSheetMaxCellWidth = 320;

// `partsim diff A B`: two folders -> frame-by-frame comparison; two files -> cmdDiff.
// One folder and one file, or a missing folder, is a usage error (exit 2).
int cmdDiffPaths(const DiffOptions& o, const DiffSheetOptions& sheet);

struct GalleryOptions {
  std::vector<std::string> scenes;  // empty: every scenes/*.toml of the current folder
  std::string outDir = "output";
  Overrides overrides;  // --size, --fps, --duration
  bool quiet = false;
};
inline constexpr int kGalleryColumns = 4, kGalleryRows = 3, kGalleryMaxCellWidth = 320;

int cmdGallery(const GalleryOptions& o);

}  // namespace partsim
