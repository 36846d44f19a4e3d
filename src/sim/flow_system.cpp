#include "sim/flow_system.h"

#include <algorithm>
#include <cstring>

#include "core/stopwatch.h"

namespace partsim {

void FlowSystem::getState(double* out) const {
  std::memcpy(out, ps_.x.data(), ps_.x.size() * sizeof(double));
}

void FlowSystem::setState(const double* in, double t) {
  std::memcpy(ps_.x.data(), in, ps_.x.size() * sizeof(double));
  ps_.t = t;  // the stage time: time-dependent fields read it
}

void FlowSystem::derivEval(double* out) {
  const std::size_t n = ps_.count();
  std::fill(out, out + 3 * n, 0.0);
  for (const auto& field : fields_) {
    Stopwatch sw;
    field->add(ps_.x.data(), n, ps_.t, out);
    field->seconds += sw.seconds();
    ++field->calls;
  }
  // Pinned particles never move, in a flow as under forces.
  for (std::size_t i = 0; i < n; ++i)
    if (ps_.invMass[i] == 0.0) std::fill(out + 3 * i, out + 3 * i + 3, 0.0);
}

void FlowSystem::syncVelocities() { derivEval(ps_.v.data()); }

}  // namespace partsim
