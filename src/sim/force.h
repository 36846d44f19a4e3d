// force.h — a force object: knows which particles it influences and adds its
// contribution into their force accumulators (unary: gravity, drag; binary: springs;
// n-ary: attraction). Virtual dispatch happens once per force per evaluation, never
// per particle. Each object times itself, so the run summary can show what it cost.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "solvers/implicit_system.h"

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

  // The faster form for implicit methods: this force's part of the step matrix
  // A = M - h ∂f/∂v - h² ∂f/∂x (symmetric form), linearised once per step at the current
  // state by prepareImplicit, then out += (its part of A)·p per CG iteration and its 3×3
  // diagonal blocks (6 per particle: xx yy zz xy xz yz) for the block-Jacobi preconditioner.
  // An implicit method uses it when every force with Jacobians linearizes().
  virtual bool linearizes() const { return false; }
  // kv (may be null): also out += (∂f/∂x)·v, symmetric form, the same sums as
  // addJacobianProducts(ps, ps.v, nullptr, kv, Symmetric), which is what this default does.
  virtual void prepareImplicit(const ParticleSystem& ps, double h, double* kv);
  virtual void addSystemProduct(const double* /*p*/, double* /*out*/) const {}
  // The same product on vectors of 4 doubles per particle (x, y, z, then a 0 in p, scratch in
  // out), for a force with systemProductPadded(): a spring reads and writes a particle with one
  // 4-wide load and store (ParticleSystem packs p once for all such forces).
  virtual bool systemProductPadded() const { return false; }
  virtual void addSystemProductPadded(const double* /*p4*/, double* /*out4*/) const {}
  virtual void addDiagonalBlocks(double* /*blocks*/) const {}
  // Its part of A as a graph (ImplicitSystem::systemGraph): pairwise terms appended to edges
  // (true), or, for a force whose part is block-diagonal (blockDiagonalSystem()), none: then
  // addDiagonalBlocks is its whole part.
  virtual bool addSystemEdges(std::vector<SystemEdge>& /*edges*/) const { return false; }
  virtual bool blockDiagonalSystem() const { return false; }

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
// the accumulators f (f[3 (i - begin) + k] for particle i), so a system of such forces is
// separable and the World can step it in cache-sized blocks of particles, each with its own
// small accumulator (sim/particle_block.h). t is the time to evaluate at (ps.t is not read,
// so blocks stepped on several threads each have their own). apply() is applyRange over all
// particles into ps.f at ps.t, in parallel over ranges of grain() particles (parallel.h).
class PerParticleForce : public Force {
 public:
  void apply(ParticleSystem& ps) final;
  virtual void applyRange(const ParticleSystem& ps, std::size_t begin, std::size_t end, double t,
                          double* f) const = 0;
  virtual std::size_t grain() const;  // parallel::kGrainParticles unless overridden

  // The fused form: a force whose applyRange is exactly f += m g (gravity: Weight, with g)
  // or f -= k v (viscous drag: Drag, with k) says so, and a block of particles under one or
  // two such forces is evaluated in one loop, forces and gather together, with the same
  // operations in the same order as the passes (ParticleSystem::fusedAccel). None: the
  // force has only its applyRange.
  struct Fused {
    enum class Kind { None, Weight, Drag };
    Kind kind = Kind::None;
    double g[3] = {0.0, 0.0, 0.0};  // Weight
    double k = 0.0;                 // Drag
  };
  virtual Fused fused() const { return {}; }
};

}  // namespace partsim
