// in_place.h — the in-place forms of the explicit steps that have one (rk4, symplectic-euler).
// A fast path (core/fast_paths.h): on a system that exposes the two halves of its state
// [x | v] as arrays (OdeSystem::positions/velocities), each stage is written straight into
// x and v, only the acceleration half of derivEval is evaluated (accelEval: the position half
// is v itself) and setTime sets the stage time. No getState/setState copies, no copy of v.
// Contract: the operations of the reference step (rk4.cpp, symplectic_euler.cpp) in the same
// order, so the same bits; tests/test_fast_paths_solvers.cpp runs both and compares.
// Selection: each integrator's step() asks inPlaceHalves() once, which is non-empty only when
// fast::enabled() and the system offers both halves.
#pragma once

#include <vector>

#include "solvers/ode_system.h"

namespace partsim::fast {

// The position and velocity halves of a system's state (dim()/2 doubles each).
struct StateHalves {
  double* x = nullptr;
  double* v = nullptr;
  explicit operator bool() const { return x != nullptr && v != nullptr; }
};

// sys's halves when the fast paths are on (fast::enabled()) and sys offers both; else empty:
// the caller takes its reference step.
StateHalves inPlaceHalves(OdeSystem& sys);

// rk4 (rk4.cpp) in place. step() advances sys by h from sys.time() and returns the number of
// derivative evaluations it made (4 accelEval calls).
class Rk4InPlace {
 public:
  int step(OdeSystem& sys, StateHalves s, double h);

 private:
  std::vector<double> x0_, acc_, a_;  // the start state, the weighted sum of the k, f/m
};

// symplectic-euler (symplectic_euler.cpp) in place. step() advances sys by h and returns the
// number of derivative evaluations it made (1 accelEval call).
class SymplecticEulerInPlace {
 public:
  int step(OdeSystem& sys, StateHalves s, double h);

 private:
  std::vector<double> a_;  // f/m
};

}  // namespace partsim::fast
