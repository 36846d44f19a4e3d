// commands.h — one function per subcommand (each in its own file), called by main.
#pragma once

#include <string>

#include "app/pipeline.h"

namespace partsim {

// `force`: print the memory estimate but do not refuse the scene for it (--force).
int cmdCheck(const std::string& scenePath, const Overrides& o, bool force);

struct DiffOptions {
  std::string a, b, diffOut;
  int threshold = 2;          // channel difference above which a pixel "differs"
  double maxDiffering = 0.0;  // allowed differing pixels: a count, or a percentage if percent
  bool percent = false;
  double minPsnr = 0.0;  // 0 = not checked
};
int cmdDiff(const DiffOptions& o);

}  // namespace partsim
