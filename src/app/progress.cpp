#include "app/progress.h"

#include <unistd.h>

#include <cstdio>

namespace partsim {

Progress::Progress(int total, bool quiet) : total_(total), enabled_(!quiet && ::isatty(2)) {}

void Progress::update(int done) {
  if (!enabled_) return;
  const double now = clock_.seconds();
  if (done < total_ && now - lastDraw_ < 0.2) return;
  lastDraw_ = now;
  const double fps = now > 0 ? done / now : 0.0;
  const double eta = fps > 0 ? (total_ - done) / fps : 0.0;
  std::fprintf(stderr, "\r\033[Kframe %d/%d  %.1f fps  ETA %d:%02d", done, total_, fps,
               static_cast<int>(eta) / 60, static_cast<int>(eta) % 60);
  std::fflush(stderr);
}

void Progress::finish() {
  if (!enabled_) return;
  std::fprintf(stderr, "\r\033[K");
  std::fflush(stderr);
}

}  // namespace partsim
