// integrator.h — one ODE step over the solver interface; one implementation per file.
// makeIntegrator("rk4") builds one by the names scenes and --integrator use.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "solvers/ode_system.h"

namespace partsim {

class Integrator {
 public:
  virtual ~Integrator() = default;
  virtual std::string_view name() const = 0;
  // Advances sys from sys.time() to sys.time() + h.
  virtual void step(OdeSystem& sys, double h) = 0;
  // Derivative evaluations so far (the cost measure that is independent of the machine).
  long long derivEvals() const { return derivEvals_; }

 protected:
  void eval(OdeSystem& sys, double* out) {
    sys.derivEval(out);
    ++derivEvals_;
  }
  long long derivEvals_ = 0;
};

// The names accepted by makeIntegrator, in the order documented.
const std::vector<std::string>& integratorNames();
// Returns nullptr for an unknown name.
std::unique_ptr<Integrator> makeIntegrator(std::string_view name);

}  // namespace partsim
