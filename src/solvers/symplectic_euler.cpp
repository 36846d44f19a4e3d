// symplectic_euler.cpp — semi-implicit (symplectic) Euler, a method for the second-order form
// x'' = a(x, v, t) of a particle system: with the state [x | v] and derivEval's second half
// a (ode_system.h),
//   v1 = v0 + h a(x0, v0, t0),   x1 = x0 + h v1.
// First order, but energy stays bounded on conservative problems (no spiral-out). Limits:
// needs that [x | v] layout (a first-order system such as a velocity field has none).
// Fast path: fast/in_place.h (the same bits, written into x and v).
#include "solvers/eigen_view.h"
#include "solvers/fast/in_place.h"
#include "solvers/integrator.h"
#include "solvers/registry.h"

namespace partsim {
namespace {

class SymplecticEuler final : public Integrator {
 public:
  std::string_view name() const override { return "symplectic-euler"; }
  void step(OdeSystem& sys, double h) override {
    if (const fast::StateHalves s = fast::inPlaceHalves(sys)) {
      derivEvals_ += inPlace_.step(sys, s, h);
      return;
    }
    referenceStep(sys, h);
  }

 private:
  // Over getState/setState/derivEval only, on the two halves of a copy of the state.
  void referenceStep(OdeSystem& sys, double h) {
    const std::size_t n = sys.dim(), half = n / 2;
    s_.resize(n);
    ds_.resize(n);
    sys.getState(s_.data());
    eval(sys, ds_.data());
    auto x = eig::view(s_.data(), half), v = eig::view(s_.data() + half, half);
    const auto a = eig::view(ds_.data() + half, half);
    eig::forSegments(half, parallel::kGrainDoubles, [&](Eigen::Index i, Eigen::Index len) {
      v.segment(i, len) += h * a.segment(i, len);
      x.segment(i, len) += h * v.segment(i, len);
    });
    sys.setState(s_.data(), sys.time() + h);
  }

  std::vector<double> s_, ds_;
  fast::SymplecticEulerInPlace inPlace_;
};

}  // namespace

std::unique_ptr<Integrator> makeSymplecticEuler() { return std::make_unique<SymplecticEuler>(); }

}  // namespace partsim
