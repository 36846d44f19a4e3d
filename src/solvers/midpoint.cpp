// midpoint.cpp — the midpoint method (second-order Runge-Kutta):
//   k1 = f(x, t),   x(t+h) = x + h f(x + h/2 k1, t + h/2).
// Second order; two derivEvals per step. Written over getState/setState/derivEval only.
#include "solvers/eigen_view.h"
#include "solvers/integrator.h"
#include "solvers/registry.h"

namespace partsim {
namespace {

class Midpoint final : public Integrator {
 public:
  std::string_view name() const override { return "midpoint"; }
  void step(OdeSystem& sys, double h) override {
    const std::size_t n = sys.dim();
    const double t0 = sys.time();
    x0_.resize(n);
    k_.resize(n);
    tmp_.resize(n);
    sys.getState(x0_.data());
    eval(sys, k_.data());
    const auto x0 = eig::view(x0_), k = eig::view(k_);
    auto tmp = eig::view(tmp_);
    eig::assignParallel(tmp, x0 + 0.5 * h * k);
    sys.setState(tmp_.data(), t0 + 0.5 * h);
    eval(sys, k_.data());
    eig::assignParallel(tmp, x0 + h * k);
    sys.setState(tmp_.data(), t0 + h);
  }

 private:
  std::vector<double> x0_, k_, tmp_;
};

}  // namespace

std::unique_ptr<Integrator> makeMidpoint() { return std::make_unique<Midpoint>(); }

}  // namespace partsim
