// progress.h — "frame k/N, fps, ETA" on stderr, only when stderr is a terminal and the
// user did not ask for --quiet. Redraws at most 5 times a second.
#pragma once

#include "core/stopwatch.h"

namespace partsim {

class Progress {
 public:
  Progress(int total, bool quiet);
  void update(int done);  // frames completed so far
  void finish();          // clears the line

 private:
  int total_;
  bool enabled_;
  Stopwatch clock_;
  double lastDraw_ = -1.0;
};

}  // namespace partsim
