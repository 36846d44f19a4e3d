// symplectic_euler.cpp — semi-implicit (symplectic) Euler: v' = v + h a(x, v); x' = x + h v'.
// First order, but energy stays bounded on conservative problems (no spiral-out).
// Uses the [x | v] halves of the state (ode_system.h).
#include "core/parallel.h"
#include "solvers/integrator.h"
#include "solvers/registry.h"

namespace partsim {
namespace {

class SymplecticEuler final : public Integrator {
 public:
  std::string_view name() const override { return "symplectic-euler"; }
  void step(OdeSystem& sys, double h) override {
    const std::size_t n = sys.dim(), half = n / 2;
    if (double* x = sys.positions(), *v = sys.velocities(); x && v) {
      // In place: the same arithmetic, without copying the state out and back.
      ds_.resize(half);
      sys.accelEval(ds_.data());
      ++derivEvals_;
      const double* a = ds_.data();
      parallel::forRange(half, parallel::kGrainDoubles, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          v[i] += h * a[i];
          x[i] += h * v[i];
        }
      });
      sys.setTime(sys.time() + h);
      return;
    }
    s_.resize(n);
    ds_.resize(n);
    sys.getState(s_.data());
    eval(sys, ds_.data());
    double* x = s_.data();
    double* v = s_.data() + half;
    const double* a = ds_.data() + half;
    parallel::forRange(half, parallel::kGrainDoubles, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        v[i] += h * a[i];
        x[i] += h * v[i];
      }
    });
    sys.setState(s_.data(), sys.time() + h);
  }

 private:
  std::vector<double> s_, ds_;
};

}  // namespace

std::unique_ptr<Integrator> makeSymplecticEuler() { return std::make_unique<SymplecticEuler>(); }

}  // namespace partsim
