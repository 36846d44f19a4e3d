#include "app/interrupt.h"

#include <csignal>

namespace partsim {
namespace {
volatile std::sig_atomic_t g_signal = 0;
extern "C" void onSignal(int sig) { g_signal = sig; }
}  // namespace

void installInterruptHandlers() {
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
}
bool interrupted() { return g_signal != 0; }
int interruptSignal() { return g_signal; }

}  // namespace partsim
