// integrator.h — one ODE step over the solver interface; one implementation per file.
// makeIntegrator("rk4") builds one by the names scenes and --integrator use.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "solvers/ode_system.h"

namespace partsim {

// Settings from [solver] that some methods use.
struct IntegratorOptions {
  double dt = 1e-3;            // the requested step; dopri5: the initial step
  double tolerance = 1e-6;     // dopri5: error tolerance per step
  double cgTolerance = 1e-10;  // implicit-euler: relative residual of the CG solve
  int cgMaxIterations = 200;   // implicit-euler: CG iteration cap
  // implicit-euler: one of cgPreconditionerNames()
  std::string cgPreconditioner = "hybrid";
  bool cgWarmStart = true;  // implicit-euler: CG starts from the last step's Δv
};

class Integrator {
 public:
  virtual ~Integrator() = default;
  virtual std::string_view name() const = 0;
  // Advances sys from sys.time() to sys.time() + h.
  virtual void step(OdeSystem& sys, double h) = 0;
  // Adaptive methods choose their own step: advance() takes one accepted step of at most
  // hMax and returns its length. Fixed-step methods take exactly hMax.
  virtual bool adaptive() const { return false; }
  virtual double advance(OdeSystem& sys, double hMax) {
    step(sys, hMax);
    return hMax;
  }
  // Derivative evaluations so far (the cost measure that is independent of the machine).
  long long derivEvals() const { return derivEvals_; }
  // Iterations of the method's linear solves so far (implicit-euler: conjugate gradients);
  // 0 for methods that solve nothing.
  virtual long long linearSolveIterations() const { return 0; }
  // A line for the run summary about the method's own work (implicit-euler: its CG
  // statistics); empty when there is nothing to say.
  virtual std::string statistics() const { return {}; }
  // What the method keeps between steps and reads in the next one (implicit-euler: the last
  // two steps' Δv, its CG's first guess), for a snapshot of the simulation; empty for methods
  // that keep nothing. restoreHistory puts back what history() returned.
  virtual std::vector<std::vector<double>> history() const { return {}; }
  virtual void restoreHistory(const std::vector<std::vector<double>>& /*h*/) {}

  // Whether stepping each part of a separable system (one whose parts' derivatives depend on
  // their own state alone) gives exactly the step of the whole: true for the fixed-step
  // explicit methods, which keep nothing between steps and treat every component alike.
  virtual bool stepsBlockwise() const { return !adaptive(); }
  // The World steps a separable system as independent blocks of particles (small enough to
  // stay in cache), on several threads, each with its own copy of this method made by
  // makeIntegrator(name()); the step then counts once here, as for the whole system.
  void addDerivEvals(long long n) { derivEvals_ += n; }

 protected:
  void eval(OdeSystem& sys, double* out) {
    sys.derivEval(out);
    ++derivEvals_;
  }
  long long derivEvals_ = 0;
};

// The names accepted by makeIntegrator, in the order documented.
const std::vector<std::string>& integratorNames();
// Those of them that step any OdeSystem, a first-order ẋ = g(x, t) too (the velocity-field
// scenes): not the second-order methods, not implicit-euler.
const std::vector<std::string>& firstOrderIntegratorNames();
// The values IntegratorOptions::cgPreconditioner accepts ([solver] cg_preconditioner).
const std::vector<std::string>& cgPreconditionerNames();
// Returns nullptr for an unknown name.
std::unique_ptr<Integrator> makeIntegrator(std::string_view name,
                                           const IntegratorOptions& options = {});

}  // namespace partsim
