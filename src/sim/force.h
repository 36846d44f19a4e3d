// force.h — a force object: knows which particles it influences and adds its
// contribution into their force accumulators (unary: gravity, drag; binary: springs;
// n-ary: attraction). Virtual dispatch happens once per force per evaluation, never
// per particle. Each object times itself, so the run summary can show what it cost.
#pragma once

#include <cstddef>
#include <string>

namespace partsim {

class ParticleSystem;

class Force {
 public:
  virtual ~Force() = default;
  virtual std::string name() const = 0;        // e.g. "gravity", "spring x12"
  virtual void apply(ParticleSystem& ps) = 0;  // f += this force's contribution
  virtual bool hasPotential() const { return false; }
  virtual double potentialEnergy(const ParticleSystem&) const { return 0.0; }

  // Jacobians for implicit integrators (Baraff & Witkin 1998), matrix-free: a force with
  // hasJacobians() adds out += (∂f/∂x)·dx + (∂f/∂v)·dv at the current state (3 per
  // particle; dx or dv may be null). Exact: the true derivative. Symmetric: a symmetric,
  // negative semi-definite approximation, which keeps the implicit system SPD for conjugate
  // gradients (springs: see spring.h). A force without Jacobians is treated explicitly by
  // implicit methods: only its f enters the step.
  enum class JacobianForm { Symmetric, Exact };
  virtual bool hasJacobians() const { return false; }
  virtual void addJacobianProducts(const ParticleSystem&, const double* /*dx*/,
                                   const double* /*dv*/, double* /*out*/, JacobianForm) const {}

  // For the blow-up guard: how this force involves particle i, or "" if it does not act on
  // it. h is the step in use (springs report their stiffness against it).
  virtual std::string involvement(const ParticleSystem&, std::size_t /*i*/, double /*h*/) const {
    return name();
  }

  double seconds = 0.0;  // wall time in apply() and Jacobian products, for the summary
  long long calls = 0;
};

}  // namespace partsim
