// euler.cpp — explicit (forward) Euler: x(t+h) = x(t) + h f(x, t). First order; one derivEval
// per step. Written over getState/setState/derivEval only.
#include "solvers/eigen_view.h"
#include "solvers/integrator.h"
#include "solvers/registry.h"

namespace partsim {
namespace {

class Euler final : public Integrator {
 public:
  std::string_view name() const override { return "euler"; }
  void step(OdeSystem& sys, double h) override {
    const std::size_t n = sys.dim();
    x_.resize(n);
    dx_.resize(n);
    sys.getState(x_.data());
    eval(sys, dx_.data());
    eig::assignParallel(eig::view(x_), eig::view(x_) + h * eig::view(dx_));
    sys.setState(x_.data(), sys.time() + h);
  }

 private:
  std::vector<double> x_, dx_;
};

}  // namespace

std::unique_ptr<Integrator> makeEuler() { return std::make_unique<Euler>(); }

}  // namespace partsim
