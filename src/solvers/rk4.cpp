// rk4.cpp — the classical fourth-order Runge-Kutta method (Witkin & Baraff's notes):
//   k1 = f(x0, t0)                  k2 = f(x0 + h/2 k1, t0 + h/2)
//   k3 = f(x0 + h/2 k2, t0 + h/2)   k4 = f(x0 + h k3, t0 + h)
//   x1 = x0 + h/6 (k1 + 2 k2 + 2 k3 + k4),
// the sum formed as ((k1 + 2 k2) + 2 k3) + k4. Fourth order; four derivEvals per step.
// Fast path: fast/in_place.h (the same bits, written into x and v).
#include "solvers/eigen_view.h"
#include "solvers/fast/in_place.h"
#include "solvers/integrator.h"
#include "solvers/registry.h"

namespace partsim {
namespace {

class RungeKutta4 final : public Integrator {
 public:
  std::string_view name() const override { return "rk4"; }
  void step(OdeSystem& sys, double h) override {
    if (const fast::StateHalves s = fast::inPlaceHalves(sys)) {
      derivEvals_ += inPlace_.step(sys, s, h);
      return;
    }
    referenceStep(sys, h);
  }

 private:
  // Over getState/setState/derivEval only: acc = Σ w_s k_s, tmp = the next stage's state.
  void referenceStep(OdeSystem& sys, double h) {
    const std::size_t n = sys.dim();
    const double t0 = sys.time();
    x0_.resize(n);
    k_.resize(n);
    acc_.resize(n);
    tmp_.resize(n);
    sys.getState(x0_.data());

    const auto x0 = eig::view(x0_), k = eig::view(k_);
    auto acc = eig::view(acc_), tmp = eig::view(tmp_);
    // One stage's updates over a range: acc = first ? k : acc + 2 k, tmp = x0 + c k.
    const auto stage = [&](bool first, double c) {
      eig::forSegments(n, parallel::kGrainDoubles, [&](Eigen::Index i, Eigen::Index len) {
        if (first)
          acc.segment(i, len) = k.segment(i, len);
        else
          acc.segment(i, len) += 2.0 * k.segment(i, len);
        tmp.segment(i, len) = x0.segment(i, len) + c * k.segment(i, len);
      });
    };

    eval(sys, k_.data());  // k1
    stage(true, 0.5 * h);
    sys.setState(tmp_.data(), t0 + 0.5 * h);
    eval(sys, k_.data());  // k2
    stage(false, 0.5 * h);
    sys.setState(tmp_.data(), t0 + 0.5 * h);
    eval(sys, k_.data());  // k3
    stage(false, h);
    sys.setState(tmp_.data(), t0 + h);
    eval(sys, k_.data());  // k4
    eig::assignParallel(tmp, x0 + (h / 6.0) * (acc + k));
    sys.setState(tmp_.data(), t0 + h);
  }

  std::vector<double> x0_, k_, acc_, tmp_;
  fast::Rk4InPlace inPlace_;
};

}  // namespace

std::unique_ptr<Integrator> makeRungeKutta4() { return std::make_unique<RungeKutta4>(); }

}  // namespace partsim
