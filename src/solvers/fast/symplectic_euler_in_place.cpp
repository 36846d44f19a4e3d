// symplectic_euler_in_place.cpp — symplectic Euler written into x and v (in_place.h):
//   a = accelEval() at (x0, v0, t0);  v1 = v0 + h a;  x1 = x0 + h v1;  t1 = t0 + h,
// per component in that order, as symplectic_euler.cpp computes it on its state copy.
#include "core/parallel.h"
#include "solvers/fast/in_place.h"

namespace partsim::fast {

int SymplecticEulerInPlace::step(OdeSystem& sys, StateHalves s, double h) {
  const std::size_t half = sys.dim() / 2;
  a_.resize(half);
  sys.accelEval(a_.data());
  double* x = s.x;
  double* v = s.v;
  const double* a = a_.data();
  parallel::forRange(half, parallel::kGrainDoubles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      v[i] += h * a[i];
      x[i] += h * v[i];
    }
  });
  sys.setTime(sys.time() + h);
  return 1;
}

}  // namespace partsim::fast
