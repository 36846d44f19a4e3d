#include "sim/flow_system.h"

#include <algorithm>
#include <cstring>

#include "core/parallel.h"
#include "core/stopwatch.h"

namespace partsim {

void FlowSystem::getState(double* out) const { parallel::copy(ps_.x.data(), ps_.x.size(), out); }

void FlowSystem::setState(const double* in, double t) {
  parallel::copy(in, ps_.x.size(), ps_.x.data());
  ps_.t = t;  // the stage time: time-dependent fields read it
}

void FlowSystem::derivEval(double* out) {
  const std::size_t n = ps_.count();
  parallel::fill(out, 3 * n, 0.0);
  const double* x = ps_.x.data();
  for (const auto& field : fields_) {
    Stopwatch sw;
    // A field's g at each point depends on that point alone: ranges of points in parallel.
    parallel::forRange(n, parallel::kGrainHeavy, [&](std::size_t b, std::size_t e) {
      field->add(x + 3 * b, e - b, ps_.t, out + 3 * b);
    });
    field->seconds += sw.seconds();
    ++field->calls;
  }
  // Pinned particles never move, in a flow as under forces.
  parallel::forRange(n, parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i)
      if (ps_.invMass[i] == 0.0) std::fill(out + 3 * i, out + 3 * i + 3, 0.0);
  });
}

void FlowSystem::syncVelocities() { derivEval(ps_.v.data()); }

}  // namespace partsim
