// implicit_system.h — what an implicit method needs beyond the solver interface: the x/v
// split by particle, masses (inverse mass 0 = pinned), the force f(x, v) alone and the
// Jacobian products (∂f/∂x)·dx + (∂f/∂v)·dv at the current state (Baraff & Witkin 1998).
// A particle system implements it; a first-order system (velocity field) does not.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "solvers/ode_system.h"

namespace partsim {

// One pairwise term of the step matrix: (e_a - e_b)ᵀ ⊗ C (e_a - e_b), C a symmetric 3×3 block
// (xx yy zz xy xz yz): C on the diagonal at a and at b, -C between them (a spring's part of A).
struct SystemEdge {
  std::uint32_t a = 0, b = 0;
  double c[6] = {0, 0, 0, 0, 0, 0};
};

class ImplicitSystem : public OdeSystem {
 public:
  // n particles: the state is [x (3n) | v (3n)] as in ode_system.h.
  virtual std::size_t particleCount() const = 0;
  virtual const double* masses() const = 0;         // n values, kg
  virtual const double* inverseMasses() const = 0;  // n values; 0 = pinned
  // f(x, v) at the current state into out[3n], every force included.
  virtual void forceEval(double* out) = 0;
  // out[3n] = (∂f/∂x)·dx + (∂f/∂v)·dv at the current state, summed over the forces that
  // provide Jacobians, in the symmetric form conjugate gradients needs. dx or dv may be
  // null (that term is skipped). Forces without Jacobians add nothing: an implicit method
  // treats them explicitly (only their f enters).
  virtual void jacobianProducts(const double* dx, const double* dv, double* out) = 0;
  // Optional faster form of the step matrix A = M - h ∂f/∂v - h² ∂f/∂x (symmetric Jacobians):
  // prepareSystem(h) linearises once per step at the current state and returns whether the
  // other two are available; systemProduct(p, out) = A·p (unfiltered); systemDiagonal
  // writes A's 3×3 diagonal blocks, 6 per particle (xx yy zz xy xz yz), for block Jacobi. Without
  // it an implicit method builds A·p from jacobianProducts and preconditions by the masses.
  // With stiffnessTimesVelocity, a successful prepareSystem also writes there what
  // jacobianProducts(v, nullptr, ·) would, (∂f/∂x)·v at the current state (the same sums), in
  // the same pass over each force (a spring's direction and length once per step, not twice).
  virtual bool prepareSystem(double /*h*/, double* /*stiffnessTimesVelocity*/ = nullptr) {
    return false;
  }
  // forceEval(out), then prepareSystem(h, stiffnessTimesVelocity): a system may do both in
  // fewer passes over its forces, with the same results.
  virtual bool forceEvalAndPrepare(double h, double* out, double* stiffnessTimesVelocity) {
    forceEval(out);
    return prepareSystem(h, stiffnessTimesVelocity);
  }
  virtual void systemProduct(const double* /*p*/, double* /*out*/) {}
  // false: not available at this state (then the masses precondition).
  virtual bool systemDiagonal(double* /*blocks*/) { return false; }
  // A (after prepareSystem) as a graph, for multilevel preconditioners: A = blockdiag(node) +
  // the sum of the edges' terms. node: 6 per particle (the mass and other per-particle terms);
  // edges replaced. false: not available (a force's part of A is neither).
  virtual bool systemGraph(std::vector<SystemEdge>& /*edges*/, double* /*node*/) { return false; }

  // Constraints with a prescribed velocity change: the z of Baraff & Witkin's modified
  // conjugate gradients (1998, section 5.3), used for collisions as in their section 6.
  // After a solve the method passes the step's end positions x1 = x0 + h (v0 + Δv) and its
  // Δv. The system constrains the normal velocity of each free particle that x1 would put
  // inside a (planar) collider, so that the step ends on the surface instead of being put back on
  // it afterwards (which would compress the particle's springs by up to h·v): it writes that
  // prescribed normal component into dv[3n], removes it in filter from then on, and returns
  // how many particles it constrained (0: the solve stands; else the method solves again
  // from dv). The constraints last until clearConstraints.
  virtual std::size_t constrainCrossings(const double* /*x1*/, double /*h*/, double* /*dv*/) {
    return 0;
  }
  virtual void clearConstraints() {}

  // Baraff & Witkin's filter S (1998, section 5): removes from a[3n] (a velocity change, a
  // residual, a product A·p) the components the particles are not free to change. By
  // default all three of a pinned particle (inverse mass 0); a system with contacts also
  // removes the normal component of particles pressed against a collider.
  virtual void filter(double* a) const {
    const std::size_t n = particleCount();
    const double* w = inverseMasses();
    for (std::size_t i = 0; i < n; ++i)
      if (w[i] == 0.0) a[3 * i + 0] = a[3 * i + 1] = a[3 * i + 2] = 0.0;
  }
};

}  // namespace partsim
