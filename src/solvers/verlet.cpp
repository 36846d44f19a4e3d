// verlet.cpp — velocity Verlet, a method for the second-order form x'' = a(x, v, t) of a
// particle system: with the state [x | v] and derivEval's second half a (ode_system.h),
//   x1 = x0 + h v0 + h²/2 a0,   v1 = v0 + h/2 (a0 + a1),   a0 = a(x0, v0, t0).
// With velocity-dependent forces a1 = a(x1, v1) is implicit in v1; it is evaluated at the
// predictor v* = v0 + h a0 instead, a1 = a(x1, v*, t0 + h), which keeps the method second
// order (the predictor's O(h²) error enters v1 multiplied by h/2). Two derivEvals per step.
// Limits: needs that [x | v] layout. Written over getState/setState/derivEval only.
#include "solvers/eigen_view.h"
#include "solvers/integrator.h"
#include "solvers/registry.h"

namespace partsim {
namespace {

class VelocityVerlet final : public Integrator {
 public:
  std::string_view name() const override { return "verlet"; }
  void step(OdeSystem& sys, double h) override {
    const std::size_t n = sys.dim(), half = n / 2;
    const double t0 = sys.time();
    s0_.resize(n);
    d0_.resize(n);
    s1_.resize(n);
    d1_.resize(n);
    sys.getState(s0_.data());
    eval(sys, d0_.data());
    const auto x0 = eig::view(s0_.data(), half), v0 = eig::view(s0_.data() + half, half);
    const auto a0 = eig::view(d0_.data() + half, half), a1 = eig::view(d1_.data() + half, half);
    auto x1 = eig::view(s1_.data(), half), v1 = eig::view(s1_.data() + half, half);
    eig::forSegments(half, parallel::kGrainDoubles, [&](Eigen::Index i, Eigen::Index len) {
      x1.segment(i, len) =
          x0.segment(i, len) + h * v0.segment(i, len) + 0.5 * h * h * a0.segment(i, len);  // x'
      v1.segment(i, len) = v0.segment(i, len) + h * a0.segment(i, len);  // predictor v*
    });
    sys.setState(s1_.data(), t0 + h);
    eval(sys, d1_.data());
    eig::assignParallel(v1, v0 + 0.5 * h * (a0 + a1));
    sys.setState(s1_.data(), t0 + h);
  }

 private:
  std::vector<double> s0_, d0_, s1_, d1_;
};

}  // namespace

std::unique_ptr<Integrator> makeVelocityVerlet() { return std::make_unique<VelocityVerlet>(); }

}  // namespace partsim
