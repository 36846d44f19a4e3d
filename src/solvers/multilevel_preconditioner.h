// multilevel_preconditioner.h — the coarse levels of the implicit step's "multilevel", "hybrid"
// (the default) and "v-cycle" CG preconditioners ([solver] cg_preconditioner): aggregation on
// the graph of the step matrix A (ImplicitSystem::systemGraph). Multilevel adds the levels: With
// block Jacobi B⁻¹ (block_jacobi.h) as the finest level,
//   z = S (B⁻¹ + P1 (D1⁻¹ + P2 (D2⁻¹ + ... + PL AL⁻¹ PLᵀ) ... P2ᵀ) P1ᵀ) S r,
// P(k) piecewise-constant prolongation from aggregates (a node and its neighbours), A(k) =
// P(k)ᵀ A(k-1) P(k) the Galerkin operators (again a node block per aggregate plus edges
// between aggregates), D(k) their 3×3 diagonal blocks and the coarsest (<= 40 nodes) solved by
// dense Cholesky. A sum of symmetric positive semi-definite terms: a valid preconditioner,
// with no extra product A·p per CG iteration.
// A preconditioner choice, not a fast path: CG reaches the same Δv within its tolerance as with
// block Jacobi or the masses, through other iterates (other bits); PARTSIM_REFERENCE does not
// change it. Limits: not mesh-independent (piecewise-constant coarse spaces are weak); needs the
// system's graph of A (else the step uses block Jacobi alone). Measurements:
// docs/notes-solvers.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "solvers/block_gauss_seidel.h"
#include "solvers/implicit_system.h"

namespace partsim {

// Items grouped: group g's are item[start[g] .. start[g + 1]).
struct GroupLists {
  std::vector<std::uint32_t> start, item;
};

class MultilevelPreconditioner {
 public:
  // How the levels are applied. Additive: addCorrection as above (the "multilevel"
  // preconditioner). Hybrid ("hybrid", the default): addCorrection's coarse part is a V-cycle
  // over the coarse levels (as applyVCycle, from level 1: block Gauss–Seidel on each level,
  // the coarsest solved exactly), added to block Jacobi at the particles; a sum of symmetric
  // positive (semi-)definite terms, with no product A·p added per CG iteration. VCycle
  // ("v-cycle"): applyVCycle, the particles too are smoothed multiplicatively.
  enum class Cycle { Additive, Hybrid, VCycle };
  void setCycle(Cycle c) { cycle_ = c; }
  // This step's levels at the system's current linearisation (after prepareSystem), its pins
  // (inverse mass 0) excluded (VCycle: every particle the filter changes). The aggregates depend
  // only on A's graph and the pins and are kept while those stay the same; each call sums the new
  // values along them. false: not available this step (no graph, aggregation does not coarsen, or
  // the coarsest level is not positive definite).
  bool prepare(ImplicitSystem& sys);
  // z += the coarse levels' part, P1 (D1⁻¹ r1 + P2 (... + PL AL⁻¹ rL)) with r(k+1) = P(k+1)ᵀ r(k),
  // for a residual r of 3 per particle (after a successful prepare).
  void addCorrection(const double* r, double* z) const;
  // The V-cycle (Cycle::VCycle, after a successful prepare): z = B r for a residual r of 3 per
  // particle, B the symmetric multiplicative multigrid preconditioner (Trottenberg, Oosterlee &
  // Schüller, Multigrid, 2001, section 2.4; as a CG preconditioner, Tatebe 1993): on each level
  // from the finest, a forward block Gauss–Seidel sweep from 0 (block_gauss_seidel.h), its
  // residual restricted, r(k+1) = P(k+1)ᵀ (r(k) − A(k) z(k)), to the next level; the coarsest
  // solved by its Cholesky factor; then back up, z(k) += P(k+1) z(k+1) and a backward sweep.
  // The finest level's matrix is the filtered S A S: the particles with a filtered component
  // (pinned, pressed against a collider, constrained) are left out of the coarse levels and
  // smoothed with the pseudo-inverse of their filtered block, so P = S P and the coarse levels
  // are exactly Pᵀ (S A S) P. Symmetric (the backward sweep is the adjoint of the forward
  // one) and positive definite (Gauss–Seidel converges on an SPD matrix, the coarsest solve is
  // exact): CG stays valid. Costs more than two products A·p per application (four 3×3 block
  // products per edge of A, against the product's one spring update).
  void applyVCycle(const double* r, double* z) const;
  // Hybrid and VCycle: z = D⁻¹ r, the particles' block Jacobi from A's graph (D_i⁻¹ =
  // (S_i A_ii S_i)⁺, as block_jacobi.h gives it, without a pass of its own over the forces).
  // The solver applies the hybrid through applyHybrid; this, then addCorrection, is the
  // two-pass form the tests hold applyHybrid's bits against.
  void applyBlockJacobi(const double* r, double* z) const;
  // Hybrid: z = applyBlockJacobi's z plus addCorrection's, bit for bit, in one pass over z.
  void applyHybrid(const double* r, double* z) const;
  // The coarse levels' sizes (nodes), finest first.
  std::vector<std::size_t> levelSizes() const;
  // Testing: the first coarse level's aggregate of each particle (-1: none), and P1ᵀ r.
  const std::vector<std::int32_t>& firstAggregates() const { return levels_.front().agg; }
  std::vector<double> firstRestriction(const double* r) const;

 private:
  // Level k+1's nodes are aggregates of level k's (level 0: the particles).
  struct Level {
    std::size_t n = 0;              // nodes
    std::vector<std::int32_t> agg;  // the finer level's node -> this level's node, -1: none
    // Per finer-level edge: the merged edge of this level it adds to (>= 0), -1: none (inside
    // an aggregate), -2 - k: node k's block (its other end is excluded).
    std::vector<std::int32_t> edgeTarget;
    std::vector<std::uint32_t> ea, eb;  // this level's edges (merged): their two nodes
    std::vector<double> node, edge;     // this step's blocks: 6 per node, 6 per edge
    // What each block sums: per node its members (finer nodes) and its finer edges to excluded
    // nodes, per edge the finer edges it merges, each in the finer level's order.
    GroupLists members, pinnedEdges, sources;
    std::vector<double> inv;  // 6 per node: inverse of the diagonal block
    BlockGraph rows;          // V-cycle: the rows of this level's matrix
    mutable std::vector<double> r, z, t;
  };
  bool sameGraph(const std::vector<std::uint8_t>& excluded) const;
  // The levels' structure from A's graph (edges_) and the pins.
  bool buildHierarchy(std::size_t n, const std::vector<std::uint8_t>& excluded);
  // Each level's node and edge blocks, and its inverse blocks; Hybrid and VCycle: also fineInv_'s
  // blocks A_ii, to be inverted by fineInverseBlocks.
  void sumGalerkinLevels();
  bool factorCoarsest();  // coarseFactor_ of the coarsest level; false: not positive definite
  static void restrictTo(const Level& coarse, const double* fine);  // coarse.r = Pᵀ fine
  static void prolongFrom(const Level& coarse, double* fine);       // fine += P coarse.z
  void coarseCycle(std::size_t l) const;         // levels_[l].z from levels_[l].r (V-cycle)
  void restrictToLevels(const double* r) const;  // every level's r
  void solveCoarsest() const;                    // the coarsest level's z = AL⁻¹ r
  void prolongAndSmooth() const;                 // the finer levels' z, coarsest to finest

  // The particles a coarse level leaves out: pinned ones (Additive, Hybrid), every particle
  // the system's filter changes (VCycle); for Hybrid and VCycle also the filter's blocks.
  std::vector<std::uint8_t> excludedParticles(const ImplicitSystem& sys);
  void fineInverseBlocks();  // fineInv_'s blocks A_ii inverted, through the filter blocks filter_

  Cycle cycle_ = Cycle::Additive;
  std::vector<SystemEdge> edges_;             // A's graph this step (systemGraph)
  GroupLists fineEdges_;                      // per particle, its edges (not to itself)
  std::vector<double> node_;                  // and its node blocks, 6 per particle
  std::vector<std::uint32_t> topoA_, topoB_;  // the graph the structure was built from
  std::vector<std::uint8_t> topoExcluded_;    // and its pins, one per particle
  std::vector<Level> levels_;
  std::vector<double> coarseFactor_;   // Cholesky factor L of the coarsest level (dense, 3n × 3n)
  std::vector<double> coarseFactorT_;  // and its transpose, for the back substitution
  // The finest level: the rows of A's graph (VCycle), each particle's filter S_i (9 per
  // particle, row-major) and D_i⁻¹ = (S_i A_ii S_i)⁺ (6 per particle), the sweep's residual.
  BlockGraph fineRows_;
  std::vector<double> filter_, fineInv_;
  std::vector<std::uint8_t> filtered_;  // per particle: S_i is not the identity
  std::vector<double> probe_[3];
  mutable std::vector<double> fineT_;
};

}  // namespace partsim
