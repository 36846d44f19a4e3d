// bench_odeint.cpp — partsim's rk4 against Boost.Odeint's runge_kutta4 on the same ODE:
// 100k particles under gravity + drag (dx/dt = v, dv/dt = (m g - k v)/m), 1000 steps of
// 1 ms from the same [[particles]] placement. Odeint steps a std::vector<double> state
// [x | v] with its vector algebra; partsim steps its World (which goes block by block, as
// the system is separable). Both single-threaded unless THREADS (partsim's simulation
// threads; Odeint's stepper stays on one). Prints the median time of each over interleaved
// repetitions, the ratio, and the largest difference of the final positions.
// Usage: bench_odeint [PARTICLES] [STEPS] [REPETITIONS] [THREADS]
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "bench_util.h"
#include "core/parallel.h"

using namespace partsim;

// How Odeint's code (instantiated here) was compiled: bench_odeint with the project's flags
// (baseline x86-64: SSE2, the two-double vectors partsim's own baseline code has too),
// bench_odeint_avx2 with -mavx2 (four-double vectors, as partsim's multi-versioned rk4 loops
// get on an AVX2 machine): the comparison against an Odeint built for this CPU.
#ifdef PARTSIM_ODEINT_AVX2
constexpr const char* kOdeintFlags = "compiled with -mavx2";
#else
constexpr const char* kOdeintFlags = "compiled with the project's flags";
#endif

int main(int argc, char** argv) {
  const long long n = argc > 1 ? std::atoll(argv[1]) : 100000;
  const int steps = argc > 2 ? std::atoi(argv[2]) : 1000;
  const int reps = argc > 3 ? std::atoi(argv[3]) : 3;
  const int threads = argc > 4 ? std::atoi(argv[4]) : 1;
  parallel::setThreads(threads);  // partsim's World only (the results are the same)
  constexpr double kH = 1e-3, kDrag = 0.01;

  const auto initial = bench::particleWorld(n, "rk4", kH, kDrag);
  const std::size_t n3 = initial->particles.x.size();
  const double mass = initial->particles.mass[0], invMass = initial->particles.invMass[0];
  const double g[3] = {0.0, -9.81, 0.0};
  // The same arithmetic as partsim's derivEval: f = 0 + m g - k v, a = f · (1/m).
  const auto rhs = [&](const std::vector<double>& s, std::vector<double>& ds, double) {
    const double* v = s.data() + n3;
    for (std::size_t i = 0; i < n3; ++i) ds[i] = v[i];
    for (std::size_t i = 0; i < n3; ++i)
      ds[n3 + i] = ((0.0 + mass * g[i % 3]) - kDrag * v[i]) * invMass;
  };

  std::vector<double> tOdeint, tPartsim, xOdeint, xPartsim;
  for (int r = 0; r < reps; ++r) {
    {
      std::vector<double> s(2 * n3);
      std::copy(initial->particles.x.begin(), initial->particles.x.end(), s.begin());
      std::copy(initial->particles.v.begin(), initial->particles.v.end(), s.begin() + n3);
      boost::numeric::odeint::runge_kutta4<std::vector<double>> stepper;
      const double t0 = bench::now();
      double t = 0.0;
      for (int k = 0; k < steps; ++k, t += kH) stepper.do_step(rhs, s, t, kH);
      tOdeint.push_back(bench::now() - t0);
      xOdeint.assign(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(n3));
    }
    {
      auto world = bench::particleWorld(n, "rk4", kH, kDrag);
      const double t0 = bench::now();
      for (int k = 0; k < steps; ++k) world->step(kH);
      tPartsim.push_back(bench::now() - t0);
      xPartsim = world->particles.x;
    }
  }
  double diff = 0.0;
  for (std::size_t i = 0; i < n3; ++i) diff = std::max(diff, std::abs(xOdeint[i] - xPartsim[i]));
  const double po = bench::median(tOdeint), pp = bench::median(tPartsim);
  std::printf(
      "rk4, %lld particles, gravity + drag, %d steps of %g s, medians of %d, partsim on %d "
      "thread(s):\n",
      n, steps, kH, reps, threads);
  std::printf("  Boost.Odeint runge_kutta4  %.3f s  (%.3f ms/step), %s\n", po, 1e3 * po / steps,
              kOdeintFlags);
  std::printf("  partsim rk4                %.3f s  (%.3f ms/step)\n", pp, 1e3 * pp / steps);
  std::printf("  ratio partsim/Odeint %.2f; largest final position difference %.2g m\n", pp / po,
              diff);
  std::printf(
      "| %lld particles, gravity + drag, rk4, %d steps of 1 ms | Boost.Odeint "
      "`runge_kutta4` (std::vector, same ODE, %s) | %.3f s | %.3f s | %.2f× | ≤ 0.5× | %s |\n",
      n, steps, kOdeintFlags, pp, po, pp / po, pp / po <= 0.5 ? "met" : "not met");
  return 0;
}
