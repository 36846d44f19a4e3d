// rk4_in_place.cpp — the classical Runge-Kutta step written into x and v (in_place.h).
// rk4.cpp's stages with k_s = [v_s, a_s] (the position half of a derivative is the velocity of
// the state it was evaluated at): the stage states x0 + c k are written over x and v, where
// accelEval then reads them, so the position half of the next k is v itself. Per component
// i < dim()/2, x[i] is written from the old v[i] before v[i] is.
#include "core/multiversion.h"
#include "core/parallel.h"
#include "solvers/fast/in_place.h"

namespace partsim::fast {
namespace {

// The loops of one stage s (1-4) on components [b, e). x0/v0: the start state (kept by stage
// 1); ax/av: the weighted sum of the k so far; a: the acceleration half of this stage's k.
// Stages 1-3: acc (+)= w k (w = 1, 2, 2), then the next stage's state x0 + c k with
// c = h/2, h/2, h (rk4.cpp's `0.5 * h * k` is (0.5 h) k: the same rounding). Stage 4:
// x0 + h/6 (acc + k).
PARTSIM_MULTIVERSION void combine(int s, double c, double h, std::size_t b, std::size_t e,
                                  double* __restrict x0, double* __restrict v0,
                                  double* __restrict ax, double* __restrict av,
                                  const double* __restrict a, double* __restrict x,
                                  double* __restrict v) {
  if (s == 1) {  // also keeps the start state (rk4.cpp's getState)
    for (std::size_t i = b; i < e; ++i) {
      const double xi = x[i], vi = v[i];
      x0[i] = xi;
      v0[i] = vi;
      ax[i] = vi;
      av[i] = a[i];
      x[i] = xi + c * vi;
      v[i] = vi + c * a[i];
    }
  } else if (s < 4) {
    for (std::size_t i = b; i < e; ++i) {
      ax[i] += 2.0 * v[i];
      av[i] += 2.0 * a[i];
      x[i] = x0[i] + c * v[i];
      v[i] = v0[i] + c * a[i];
    }
  } else {
    const double h6 = h / 6.0;
    for (std::size_t i = b; i < e; ++i) {
      x[i] = x0[i] + h6 * (ax[i] + v[i]);
      v[i] = v0[i] + h6 * (av[i] + a[i]);
    }
  }
}

}  // namespace

int Rk4InPlace::step(OdeSystem& sys, StateHalves s, double h) {
  const std::size_t half = sys.dim() / 2;
  const double t0 = sys.time();
  x0_.resize(2 * half);
  acc_.resize(2 * half);
  a_.resize(half);
  double* x0 = x0_.data();
  double* acc = acc_.data();
  double* a = a_.data();
  // Stage `stage` after its k = [v, a]: accumulate, then write the next stage's state at time t.
  const auto combineThenSetTime = [&](int stage, double c, double t) {
    parallel::forRange(half, parallel::kGrainDoubles, [&](std::size_t b, std::size_t e) {
      combine(stage, c, h, b, e, x0, x0 + half, acc, acc + half, a, s.x, s.v);
    });
    sys.setTime(t);
  };
  sys.accelEval(a);  // k1
  combineThenSetTime(1, 0.5 * h, t0 + 0.5 * h);
  sys.accelEval(a);  // k2
  combineThenSetTime(2, 0.5 * h, t0 + 0.5 * h);
  sys.accelEval(a);  // k3
  combineThenSetTime(3, h, t0 + h);
  sys.accelEval(a);  // k4
  combineThenSetTime(4, h, t0 + h);
  return 4;
}

}  // namespace partsim::fast
