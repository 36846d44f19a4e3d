// substep_report.h — the summary line of --substep-on-instability: which frames the
// blow-up guard made retry at a smaller step, e.g.
//   substeps   3 frames retried: frame 12 at dt/4, frame 13 at dt/2, frame 14 at dt/2
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "app/pipeline.h"

namespace partsim {

struct FrameRetry {
  int frame = 0, lane = 0, halvings = 0;  // the frame was completed at dt / 2^halvings
};

inline void printRetries(const RunOptions& opt, const std::vector<FrameRetry>& retries,
                         bool lanes) {
  std::FILE* out = opt.summaryOut ? opt.summaryOut : stdout;
  std::string list;
  const std::size_t shown = 20;  // a long run lists the first 20
  for (std::size_t i = 0; i < retries.size() && i < shown; ++i) {
    const FrameRetry& r = retries[i];
    list += (i ? ", frame " : ": frame ") + std::to_string(r.frame) +
            (lanes ? " (lane " + std::to_string(r.lane) + ")" : std::string()) + " at dt/" +
            std::to_string(1LL << r.halvings);
  }
  if (retries.size() > shown) list += ", …";
  std::fprintf(out, "  %-10s %zu frames retried%s\n", "substeps", retries.size(), list.c_str());
  std::fflush(out);
}

}  // namespace partsim
