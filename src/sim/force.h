// force.h — a force object (Witkin & Baraff, "Particle System Dynamics"): it knows which
// particles it influences and adds its contribution into their force accumulators (unary:
// gravity, drag; binary: springs; n-ary: attraction). Virtual dispatch happens once per force
// per evaluation, never per particle. Each object times itself, so the run summary can show
// what it cost.
//
// A new force needs name() and apply(). Everything else is optional: a potential (for the
// energy plots), Jacobian products (implicit methods treat a force without them explicitly),
// and, for the implicit step's faster matrix form, the StepMatrixForce interface
// (sim/step_matrix_force.h).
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
  // The energy balance (World::EnergyBalance): the power P = Σ_i f_nc,i · v_i of this
  // force's non-conservative part at the current state, and whether it has one. A force
  // with a potential is conservative, f = -∇U (the default: P = 0); a force without one is
  // non-conservative as a whole (PerParticleForce computes its P); a force with both
  // (damped springs: the damping) overrides both.
  virtual bool conservative() const { return hasPotential(); }
  virtual double nonConservativePower(const ParticleSystem&) const { return 0.0; }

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

// A unary force whose value on particle i depends on particle i's own state (and t) alone:
// gravity, drag, the force fields. applyRange adds it for particles [begin, end) only into
// the accumulators f (f[3 (i - begin) + k] for particle i), at time t (ps.t is not read).
// apply() is applyRange over all particles into ps.f at ps.t, in parallel over ranges of
// grain() particles (parallel.h). A system of such forces only is separable: the fast layer
// steps it in cache-sized blocks of particles (sim/fast/particle_block.h).
class PerParticleForce : public Force {
 public:
  void apply(ParticleSystem& ps) final;
  virtual void applyRange(const ParticleSystem& ps, std::size_t begin, std::size_t end, double t,
                          double* f) const = 0;
  virtual std::size_t grain() const;  // parallel::kGrainParticles unless overridden
  // Σ_i f_i · v_i over all particles when the force has no potential, else 0 (force.h).
  double nonConservativePower(const ParticleSystem& ps) const override;
};

}  // namespace partsim
