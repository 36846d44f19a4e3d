#include "app/interrupt.h"

#include <csignal>

namespace partsim {
namespace {
StopFlag g_stop;
extern "C" void onSignal(int sig) { g_stop.request(sig); }
}  // namespace

void installInterruptHandlers() {
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
}
bool interrupted() { return g_stop.requested(); }
int interruptSignal() { return g_stop.signal(); }
const StopFlag& interruptFlag() { return g_stop; }

}  // namespace partsim
