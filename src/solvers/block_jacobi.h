// block_jacobi.h — the block-Jacobi preconditioner of the implicit step's CG
// ([solver] cg_preconditioner = "block-jacobi"; also the finest level of "multilevel").
// What: z_i = B_i⁻¹ r_i per particle, B_i the 3×3 diagonal block of the step matrix A
// (ImplicitSystem::systemDiagonal; for a particle pressed against a collider, its block of the
// filtered S A S). The caller applies it as S B⁻¹ S, symmetric positive definite on the free
// directions, so CG converges to the same Δv as with the mass diagonal (other iterates, other
// bits: a preconditioner choice, not a fast path).
// Limits: needs the system's cached linearisation (ImplicitSystem::prepareSystem); a block that
// is not positive definite (NaN forces) falls back to the inverse of its diagonal.
#pragma once

#include <cstddef>
#include <vector>

#include "solvers/implicit_system.h"

namespace partsim {

// Inverts n symmetric 3×3 blocks (xx yy zz xy xz yz) in place, by the adjugate; one that is not
// positive definite gets the inverses of its diagonal entries (0 for a zero entry).
void invertBlocks(double* blocks, std::size_t n);

// z = B r for one symmetric 3×3 block b (xx yy zz xy xz yz).
inline void applyBlock(const double* b, const double* r, double* z) {
  z[0] = b[0] * r[0] + b[3] * r[1] + b[4] * r[2];
  z[1] = b[3] * r[0] + b[1] * r[1] + b[5] * r[2];
  z[2] = b[4] * r[0] + b[5] * r[1] + b[2] * r[2];
}

class BlockJacobi {
 public:
  // The inverse blocks of A at the system's current linearisation; false: the system has no
  // diagonal blocks at this state.
  bool prepare(ImplicitSystem& sys);
  // z = B⁻¹ r over every particle (unfiltered; r and z of 3 per particle, not aliased).
  void apply(const double* r, double* z) const;

 private:
  std::vector<double> inv_;  // 6 per particle
};

}  // namespace partsim
