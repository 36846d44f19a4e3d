// velocity_field.h — velocity fields g(x, t) for the lecture's "particle in a flow
// field": ẋ = g(x, t), a first-order ODE whose solutions are integral curves. Fields add
// up; FlowSystem (sim/flow_system.h) integrates them. Unlike forces they set the
// velocity directly, so mass plays no part. Each field times itself for the summary.
#pragma once

#include <array>
#include <cstddef>
#include <string>

namespace partsim {

using FlowVec = std::array<double, 3>;

class VelocityField {
 public:
  virtual ~VelocityField() = default;
  virtual std::string name() const = 0;
  // g[3i..3i+2] += g(x_i, t) for the n points x[3i..3i+2].
  virtual void add(const double* x, std::size_t n, double t, double* g) const = 0;

  double seconds = 0.0;  // wall time spent in add(), for the summary
  long long calls = 0;
};

// Rigid rotation about the line through `center` along the unit `axis`:
//   g = ω â × (x − c).  Integral curves are circles about the axis, of period 2π/|ω|.
class RotationField final : public VelocityField {
 public:
  RotationField(FlowVec center, FlowVec axis, double omega) : c_(center), a_(axis), omega_(omega) {}
  std::string name() const override { return "rotation"; }
  void add(const double* x, std::size_t n, double t, double* g) const override;

 private:
  FlowVec c_, a_;
  double omega_;
};

// The time-periodic double gyre (Shadden, Lekien & Marsden 2005) on the domain
// [0, 2] × [0, 1] of local coordinates (ξ, η) = ((x − o)·e_x, (x − o)·e_y) / size:
//   ψ = A sin(π f(ξ, t)) sin(π η),  f = ε sin(ωt) ξ² + (1 − 2ε sin(ωt)) ξ,
//   u = −∂ψ/∂η = −π A sin(π f) cos(π η),  v = ∂ψ/∂ξ = π A cos(π f) sin(π η) ∂f/∂ξ,
//   g = size (u e_x + v e_y)   (no motion along e_x × e_y).
// Divergence-free (a stream function); the domain boundary is invariant (the walls
// ξ = 0, 2 and η = 0, 1 are streamlines), and the formula continues outside it.
class DoubleGyreField final : public VelocityField {
 public:
  DoubleGyreField(FlowVec origin, FlowVec ex, FlowVec ey, double size, double amplitude,
                  double epsilon, double omega)
      : o_(origin), ex_(ex), ey_(ey), size_(size), a_(amplitude), eps_(epsilon), omega_(omega) {}
  std::string name() const override { return "double-gyre"; }
  void add(const double* x, std::size_t n, double t, double* g) const override;

 private:
  FlowVec o_, ex_, ey_;  // ex_, ey_ orthonormal
  double size_, a_, eps_, omega_;
};

// A uniform flow: g = u everywhere (straight integral curves).
class UniformField final : public VelocityField {
 public:
  explicit UniformField(FlowVec velocity) : u_(velocity) {}
  std::string name() const override { return "uniform"; }
  void add(const double* x, std::size_t n, double t, double* g) const override;

 private:
  FlowVec u_;
};

}  // namespace partsim
