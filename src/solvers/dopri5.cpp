// dopri5.cpp — Dormand–Prince 5(4) (Hairer, Nørsett & Wanner I, Table II.5.2): seven
// stages, the 5th-order solution is propagated (local extrapolation) and the difference to
// the embedded 4th-order one is the error estimate. Step-size control (HNW I, II.4):
//   err = sqrt(1/n Σ (e_i / sc_i)²),  sc_i = atol + rtol max(|y0_i|, |y1_i|),  atol = rtol = tol
//   accept if err <= 1;  h_new = h min(5, max(0.2, 0.9 err^(-1/5 + 0.75 β) err_prev^β))
//   (PI control, β = 0.04; no growth right after a rejection). A rejected step is retried
//   from the same state with h min(1, max(0.2, 0.9 err^(-1/5))). h never exceeds hMax;
//   a step cut short by hMax keeps the proposal for the next call.
// Underflow: a step the controller must shrink below 1e-14 max(1, |t|) throws RunError.
// Written over getState/setState/derivEval only.
//
// Limits: no FSAL ("first same as last": k7 of a step is k1 of the next): between two
// advance() calls the World applies collisions, removes and emits particles, so k1 is evaluated
// fresh at the start of every advance() (7 evaluations per accepted step, not 6); it is reused
// for the retries after a rejection (same state). Notes: docs/notes-solvers.md.
#include "solvers/dopri5.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/parallel.h"
#include "solvers/eigen_view.h"
#include "solvers/registry.h"

namespace partsim {
namespace {

// Butcher tableau (c_i, a_ij), 5th-order weights b (= row 7 of a, b7 = 0) and error
// weights e = b - b̂ (b̂: the embedded 4th-order weights).
constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                 a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                 a65 = -5103.0 / 18656;
constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784,
                 b6 = 11.0 / 84;
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                 e6 = 22.0 / 525, e7 = -1.0 / 40;

constexpr double kSafety = 0.9;
constexpr double kBeta = 0.04;  // PI controller weight of the previous error
constexpr double kMinFactor = 0.2;
constexpr double kMaxFactor = 5.0;
constexpr double kUnderflow = 1e-14;  // h < kUnderflow max(1, |t|) is below round-off of t

using eig::assignParallel;
using eig::view;

bool allFinite(const std::vector<double>& a) {
  return parallel::findFirst(a.size(), parallel::kGrainDoubles,
                             [&](std::size_t i) { return !std::isfinite(a[i]); }) == a.size();
}

}  // namespace

Dopri5::Dopri5(double initialStep, double tolerance) : hNext_(initialStep), tol_(tolerance) {}

double Dopri5::errorNorm(double h) const {
  const std::size_t n = y0_.size();
  if (n == 0) return 0.0;
  // RMS of err_i / (tol + tol max(|y0_i|, |y1_i|)), err = h Σ e_j k_j (5th − 4th order).
  // The squared ratios element by element in parallel, then one sum over them in order.
  const auto err = h * (e1 * view(k_[0]) + e3 * view(k_[2]) + e4 * view(k_[3]) + e5 * view(k_[4]) +
                        e6 * view(k_[5]) + e7 * view(k_[6]))
                           .array();
  const auto scale = tol_ + tol_ * view(y0_).array().abs().max(view(y1_).array().abs());
  ratio2_.resize(static_cast<Eigen::Index>(n));
  assignParallel(ratio2_, (err / scale).square());
  return std::sqrt(ratio2_.sum() / static_cast<double>(n));
}

double Dopri5::advance(OdeSystem& sys, double hMax) {
  if (!(hMax > 0.0)) return 0.0;
  const std::size_t n = sys.dim();
  const double t0 = sys.time();
  y0_.resize(n);
  y1_.resize(n);
  tmp_.resize(n);
  for (auto& k : k_) k.resize(n);
  sys.getState(y0_.data());
  eval(sys, k_[0].data());  // fresh k1, never the FSAL k7 (see the top of this file)
  if (!allFinite(y0_) || !allFinite(k_[0])) {
    std::ostringstream msg;
    msg << "dopri5: the state or its derivative is not finite at t = " << t0
        << " s. Hint: a smaller tolerance, or integrator = \"implicit-euler\" for stiff springs.";
    throw UnstableError(msg.str());
  }

  const double hProposed = hNext_;
  const double hMin = kUnderflow * std::max(1.0, std::abs(t0));
  double h = std::min(hProposed, hMax);
  bool rejectedBefore = false;
  // Stage i evaluates f at y0 + h Σ a_ij k_j (Eigen expressions over the stage buffers).
  const auto stage = [&](double c, const auto& combination, std::vector<double>& out) {
    assignParallel(view(tmp_), view(y0_) + h * combination);
    sys.setState(tmp_.data(), t0 + c * h);
    eval(sys, out.data());
  };
  const auto k1 = view(k_[0]), k2 = view(k_[1]), k3 = view(k_[2]), k4 = view(k_[3]),
             k5 = view(k_[4]), k6 = view(k_[5]);
  auto& k7 = k_[6];
  for (;;) {
    // The caller may ask for a tiny last step to a frame time; only a step the controller
    // had to shrink below round-off is an underflow.
    if (h < hMin && h < hMax) {
      sys.setState(y0_.data(), t0);
      std::ostringstream msg;
      msg << "dopri5: the step size underflowed at t = " << t0 << " s (h = " << h << " s < " << hMin
          << " s): the tolerance " << tol_
          << " cannot be met. Hint: a looser tolerance, or integrator = \"implicit-euler\" if "
             "the springs are stiff.";
      throw RunError(msg.str());
    }
    stage(c2, a21 * k1, k_[1]);
    stage(c3, a31 * k1 + a32 * k2, k_[2]);
    stage(c4, a41 * k1 + a42 * k2 + a43 * k3, k_[3]);
    stage(c5, a51 * k1 + a52 * k2 + a53 * k3 + a54 * k4, k_[4]);
    stage(1.0, a61 * k1 + a62 * k2 + a63 * k3 + a64 * k4 + a65 * k5, k_[5]);
    assignParallel(view(y1_), view(y0_) + h * (b1 * k1 + b3 * k3 + b4 * k4 + b5 * k5 + b6 * k6));
    sys.setState(y1_.data(), t0 + h);
    eval(sys, k7.data());  // at y1: needed by the error estimate (and FSAL, unused here)

    const double err = errorNorm(h);
    if (err <= 1.0) {
      ++accepted_;
      // A step cut short by hMax (the frame time) was not the controller's choice, and the
      // error of a tiny one is round-off: keep the earlier proposal (and error history).
      if (!rejectedBefore && hMax < hProposed) return h;  // sys is at (y1, t0 + h)
      // PI control (Gustafsson; HNW I, IV.2 and the DOPRI5 code): h_new = 0.9 h
      // err^-(1/5 - 0.75 β) err_prev^β. β = 0 is the classical (err)^(-1/5); β = 0.04
      // damps the accept/reject oscillation of the error along a periodic orbit.
      const double errC = std::max(err, 1e-4);  // err = 0: grow by the maximum factor
      const double hOpt =
          h * kSafety * std::pow(errC, -(0.2 - 0.75 * kBeta)) * std::pow(errPrev_, kBeta);
      errPrev_ = errC;
      // No growth right after a rejection (HNW I, II.4): the error just proved sensitive.
      hNext_ = std::clamp(hOpt, kMinFactor * h, (rejectedBefore ? 1.0 : kMaxFactor) * h);
      return h;  // sys is at (y1, t0 + h)
    }
    ++rejected_;
    rejectedBefore = true;
    h *= std::isfinite(err) ? std::max(kMinFactor, kSafety * std::pow(err, -0.2)) : kMinFactor;
  }
}

void Dopri5::step(OdeSystem& sys, double h) {
  const double target = sys.time() + h;
  const double eps = 1e-12 * std::max(1.0, std::abs(target));
  while (target - sys.time() > eps) advance(sys, target - sys.time());
  // Land exactly on target, free of the rounding of the sum of the accepted steps.
  tmp_.resize(sys.dim());
  sys.getState(tmp_.data());
  sys.setState(tmp_.data(), target);
}

std::unique_ptr<Integrator> makeDormandPrince5(const IntegratorOptions& options) {
  return std::make_unique<Dopri5>(options.dt, options.tolerance);
}

}  // namespace partsim
