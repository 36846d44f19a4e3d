// dopri5.h — Dormand–Prince 5(4), the adaptive, error-controlled explicit Runge–Kutta
// method (Hairer, Nørsett & Wanner, "Solving ODEs I", II.4–5). advance(sys, hMax) takes one
// accepted step of at most hMax and returns its length; the controller proposes the next.
// Limits: explicit, so stiff springs force tiny steps (use implicit-euler); 7 derivEvals
// per accepted step (k1 is always fresh, no FSAL: see dopri5.cpp), 6 per rejected retry.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "solvers/integrator.h"

namespace partsim {

class Dopri5 final : public Integrator {
 public:
  // initialStep: the first step tried (the scene's dt); tolerance: atol = rtol of the
  // per-step error norm.
  Dopri5(double initialStep, double tolerance);
  std::string_view name() const override { return "dopri5"; }
  bool adaptive() const override { return true; }
  // Advances by exactly h, in as many accepted steps as the tolerance needs.
  void step(OdeSystem& sys, double h) override;
  double advance(OdeSystem& sys, double hMax) override;

  long long acceptedSteps() const { return accepted_; }
  long long rejectedSteps() const { return rejected_; }
  double proposedStep() const { return hNext_; }  // what the next advance() will try
  double tolerance() const { return tol_; }

 private:
  // Error norm of the step just tried (RMS of err_i / (atol + rtol max(|y0_i|, |y1_i|))).
  double errorNorm(double h) const;

  double hNext_;
  double tol_;
  double errPrev_ = 1e-4;
  long long accepted_ = 0, rejected_ = 0;
  std::vector<double> y0_, y1_, tmp_;
  std::array<std::vector<double>, 7> k_;
  mutable Eigen::ArrayXd ratio2_;  // errorNorm's (err_i / sc_i)², aligned like Eigen's temporaries
};

}  // namespace partsim
