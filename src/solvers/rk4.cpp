// rk4.cpp — the classical fourth-order Runge-Kutta method:
// x(t+h) = x + h/6 (k1 + 2 k2 + 2 k3 + k4).
#include "core/multiversion.h"
#include "core/parallel.h"
#include "solvers/integrator.h"
#include "solvers/registry.h"

namespace partsim {
namespace {

class RungeKutta4 final : public Integrator {
 public:
  std::string_view name() const override { return "rk4"; }
  void step(OdeSystem& sys, double h) override {
    const std::size_t n = sys.dim();
    const double t0 = sys.time();
    if (double* x = sys.positions(), *v = sys.velocities(); x && v) {
      stepInPlace(sys, x, v, h, t0);
      return;
    }
    x0_.resize(n);
    k_.resize(n);
    acc_.resize(n);
    tmp_.resize(n);
    sys.getState(x0_.data());

    eval(sys, k_.data());  // k1
    parallel::forRange(n, parallel::kGrainDoubles, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        acc_[i] = k_[i];
        tmp_[i] = x0_[i] + 0.5 * h * k_[i];
      }
    });
    sys.setState(tmp_.data(), t0 + 0.5 * h);
    eval(sys, k_.data());  // k2
    parallel::forRange(n, parallel::kGrainDoubles, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        acc_[i] += 2.0 * k_[i];
        tmp_[i] = x0_[i] + 0.5 * h * k_[i];
      }
    });
    sys.setState(tmp_.data(), t0 + 0.5 * h);
    eval(sys, k_.data());  // k3
    parallel::forRange(n, parallel::kGrainDoubles, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        acc_[i] += 2.0 * k_[i];
        tmp_[i] = x0_[i] + h * k_[i];
      }
    });
    sys.setState(tmp_.data(), t0 + h);
    eval(sys, k_.data());  // k4
    parallel::forRange(n, parallel::kGrainDoubles, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) tmp_[i] = x0_[i] + (h / 6.0) * (acc_[i] + k_[i]);
    });
    sys.setState(tmp_.data(), t0 + h);
  }

 private:
  // The same arithmetic on a system that exposes its [x | v] halves (ode_system.h): each
  // stage's state x0 + c h k is written straight into x and v (no setState copy), and the
  // position half of k, which is v, is read from v itself (no derivEval copy). Per component
  // i < n/2: k[i] = v[i] and k[n/2 + i] = a[i], so x[i] is written from the old v[i] before
  // v[i] is. Fewer passes over the state, bit-identical results.
  void stepInPlace(OdeSystem& sys, double* x, double* v, double h, double t0) {
    const std::size_t half = sys.dim() / 2;
    x0_.resize(2 * half);
    acc_.resize(2 * half);
    k_.resize(half);
    double* x0 = x0_.data();
    double* acc = acc_.data();
    double* a = k_.data();
    // Stage s of 4 on components [b, e): after k_s = [v, a], as the copying path computes it.
    const auto stage = [&](int s, double c) {
      parallel::forRange(half, parallel::kGrainDoubles, [&](std::size_t b, std::size_t e) {
        combine(s, c, h, b, e, x0, x0 + half, acc, acc + half, a, x, v);
      });
    };
    sys.accelEval(a);  // k1
    ++derivEvals_;
    stage(1, 0.5 * h);
    sys.setTime(t0 + 0.5 * h);
    sys.accelEval(a);  // k2
    ++derivEvals_;
    stage(2, 0.5 * h);
    sys.setTime(t0 + 0.5 * h);
    sys.accelEval(a);  // k3
    ++derivEvals_;
    stage(3, h);
    sys.setTime(t0 + h);
    sys.accelEval(a);  // k4
    ++derivEvals_;
    stage(4, h);
    sys.setTime(t0 + h);
  }

  // The loops of stepInPlace for components [b, e) (x0/v0: the start state, kept by stage 1;
  // ax/av: the weighted sum of the k so far; a: the acceleration half of this stage's k). Stages
  // 1-3: acc (+)= w k, then the next stage's state x0 + c k with c = h/2, h/2, h (the copying
  // path's `0.5 * h * k` is (0.5 h) k, so the same rounding). Stage 4: x0 + h/6 (acc + k).
  PARTSIM_MULTIVERSION static void combine(int s, double c, double h, std::size_t b, std::size_t e,
                                           double* __restrict x0, double* __restrict v0,
                                           double* __restrict ax, double* __restrict av,
                                           const double* __restrict a, double* __restrict x,
                                           double* __restrict v) {
    if (s == 1) {  // also keeps the start state (the copying path's getState)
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

  std::vector<double> x0_, k_, acc_, tmp_;
};

}  // namespace

std::unique_ptr<Integrator> makeRungeKutta4() { return std::make_unique<RungeKutta4>(); }

}  // namespace partsim
