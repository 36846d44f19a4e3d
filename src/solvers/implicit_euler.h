// implicit_euler.h — Baraff & Witkin 1998 implicit Euler: one linearised backward-Euler step
// per call, solved by conjugate gradients, stable for stiff springs at any step. Needs an
// ImplicitSystem (implicit_system.h); stepping any other OdeSystem throws RunError.
// The CG statistics (iterations, solves that stopped short) feed the run summary.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "solvers/implicit_system.h"
#include "solvers/integrator.h"

namespace partsim {

class ImplicitEuler final : public Integrator {
 public:
  explicit ImplicitEuler(const IntegratorOptions& options = {});
  std::string_view name() const override { return "implicit-euler"; }
  void step(OdeSystem& sys, double h) override;
  bool stepsBlockwise() const override { return false; }  // needs the whole ImplicitSystem

  double cgTolerance() const { return tolerance_; }
  int cgMaxIterations() const { return maxIterations_; }
  long long cgIterations() const { return iterations_; }  // total over all solves
  long long linearSolveIterations() const override { return iterations_; }
  long long cgSolves() const { return solves_; }
  int cgMostIterations() const { return mostIterations_; }  // in any one solve
  // Solves that stopped without reaching the tolerance: the cap was hit, or the matrix
  // was not positive definite along a search direction. The step still completes with
  // the best Δv found (a warning in the summary, not an error).
  long long cgUnconverged() const { return unconverged_; }
  // Particles constrained to land on a collider (ImplicitSystem::constrainCrossings), and the
  // extra solves that took.
  long long crossingConstraints() const { return constrained_; }
  long long constrainedSolves() const { return constrainedSolves_; }
  // Solves preconditioned by block Jacobi (the rest used the mass diagonal).
  long long cgBlockJacobiSolves() const { return blockJacobiSolves_; }
  // One line for the run summary, e.g. "CG 1200 it in 400 solves (max 4)".
  std::string statistics() const override;

  // The CG preconditioner ([solver] cg_preconditioner; default multilevel): the mass diagonal
  // M⁻¹, block Jacobi (the inverses of A's 3×3 diagonal blocks; used only where the system
  // provides them, else the masses), or multilevel (block Jacobi plus aggregation levels).
  enum class Preconditioner { Mass, BlockJacobi, Multilevel };
  // By its scene name (cgPreconditionerNames(), in the enum's order: mass, block-jacobi,
  // multilevel); throws InputError for any other.
  static Preconditioner preconditionerFromName(const std::string& name);
  void setPreconditioner(Preconditioner p) { preconditioner_ = p; }
  Preconditioner preconditioner() const { return preconditioner_; }
  // Warm start (B&W 1998 section 5.3; [solver] cg_warm_start, default on): CG starts from the
  // last step's Δv, or once there are two, from their extrapolation 2 Δv(n-1) - Δv(n-2),
  // filtered; dropped for zero in a step where it is the worse guess.
  void setWarmStart(bool on) { warmStart_ = on; }
  bool warmStart() const { return warmStart_; }
  // The multilevel preconditioner's coarse level sizes (nodes) at the last step; empty if unused.
  std::vector<std::size_t> levelSizes() const {
    std::vector<std::size_t> s;
    if (multilevel_)
      for (const Level& l : levels_) s.push_back(l.n);
    return s;
  }

 private:
  // A·p = M p - h ∂f/∂v p - h² ∂f/∂x p, filtered (ImplicitSystem::filter, B&W's S).
  void applyMatrix(ImplicitSystem& sys, double h, const double* p, double* out);
  // z = the preconditioner applied to r (block Jacobi when linearised_, else M⁻¹), filtered.
  void precondition(const ImplicitSystem& sys, const double* r, double* z) const;
  bool prepareBlockJacobi(ImplicitSystem& sys);  // false: not available this step
  bool prepareMultilevel(ImplicitSystem& sys);   // false: not available this step
  // Preconditioned CG on A Δv = S b from dv_: zero, the last step's Δv (Warm: dropped for
  // zero when its residual is larger than b's), or a first guess whose constrained components
  // are final (Constrained); false when b is not finite (then Δv carries the NaN on).
  enum class Guess { Zero, Warm, Constrained };
  bool solve(ImplicitSystem& sys, double h, Guess guess);
  double dotChunked(const double* a, const double* b);          // aᵀb over n3_, in fixed chunks
  void multilevelCorrection(const double* r, double* z) const;  // z += coarse levels' part

  // Multilevel (additive, aggregation): level k+1's nodes are aggregates of level k's.
  struct Level {
    std::size_t n = 0;              // nodes
    std::vector<std::int32_t> agg;  // the finer level's node -> this level's node, -1: none
    // Per finer-level edge: the merged edge of this level it adds to (>= 0), -1: none (inside
    // an aggregate), -2 - k: node k's block (its other end is excluded).
    std::vector<std::int32_t> edgeTarget;
    std::vector<std::uint32_t> ea, eb;  // this level's edges (merged): their two nodes
    std::vector<double> node, edge;     // this step's blocks: 6 per node, 6 per edge
    std::vector<double> inv;            // 6 per node: inverse of the diagonal block
    mutable std::vector<double> r, z;
  };
  // The levels' structure, from A's graph and the pins; kept while they stay the same.
  bool buildHierarchy(std::size_t n, const std::vector<std::uint8_t>& excluded);
  std::vector<std::uint32_t> topoA_, topoB_;  // the graph the structure was built from
  std::vector<std::uint8_t> topoExcluded_;    // and its pins, one per particle
  std::vector<Level> levels_;
  std::vector<double> coarseFactor_;   // Cholesky factor L of the coarsest level (dense, 3n × 3n)
  std::vector<double> coarseFactorT_;  // and its transpose, for the back substitution
  std::vector<SystemEdge> edges_;
  std::vector<double> node_;

  double tolerance_;
  int maxIterations_;
  long long iterations_ = 0, solves_ = 0, unconverged_ = 0, blockJacobiSolves_ = 0,
            constrained_ = 0, constrainedSolves_ = 0;
  int mostIterations_ = 0;
  std::vector<double> s_, f0_, bRaw_, b_, dv_, r_, z_, p_, q_, hp_, h2p_, x1_;
  const double* invMass_ = nullptr;
  const double* mass_ = nullptr;
  std::size_t n3_ = 0;
  Preconditioner preconditioner_ = Preconditioner::Mass;
  bool warmStart_ = false;
  bool linearised_ = false;               // this step uses the system's cached linearisation
  bool blockJacobi_ = false;              // this step preconditions by blockInv_ (else M⁻¹)
  bool multilevel_ = false;               // ... plus the coarse levels
  std::vector<double> blockInv_;          // 6 per particle: inverse diagonal blocks of A
  std::vector<double> dvPrev_, dvPrev2_;  // the last two steps' Δv: the next solve's first guess
  std::vector<double> partial_;           // the chunk sums of a reduction (chunkedSum)
};

}  // namespace partsim
