// implicit_euler.h — Baraff & Witkin 1998 implicit Euler: one linearised backward-Euler step
// per call, solved by conjugate gradients, stable for stiff springs at any step. Needs an
// ImplicitSystem (implicit_system.h); stepping any other OdeSystem throws RunError.
// The CG statistics (iterations, solves that stopped short) feed the run summary.
#pragma once

#include <string>
#include <vector>

#include "solvers/block_jacobi.h"
#include "solvers/implicit_system.h"
#include "solvers/integrator.h"
#include "solvers/multilevel_preconditioner.h"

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

  // The CG preconditioner ([solver] cg_preconditioner): the mass diagonal M⁻¹, block Jacobi
  // (the inverses of A's 3×3 diagonal blocks; used only where the system provides them, else
  // the masses), multilevel (block Jacobi plus aggregation levels, added), hybrid (the default:
  // block Jacobi plus a V-cycle over the same coarse levels), or v-cycle (a V-cycle whose
  // finest level is the particles; where the system has no graph of A, block Jacobi). See
  // multilevel_preconditioner.h.
  enum class Preconditioner { Mass, BlockJacobi, Multilevel, Hybrid, VCycle };
  // By its scene name (cgPreconditionerNames(), in the enum's order: mass, block-jacobi,
  // multilevel, hybrid, v-cycle); throws InputError for any other.
  static Preconditioner preconditionerFromName(const std::string& name);
  void setPreconditioner(Preconditioner p);
  Preconditioner preconditioner() const { return preconditioner_; }
  // Warm start (B&W 1998 section 5.3; [solver] cg_warm_start, default on): CG starts from the
  // last step's Δv, or once there are two, from their extrapolation 2 Δv(n-1) - Δv(n-2),
  // filtered. Where the preconditioner has coarse levels this step (multilevel, hybrid, v-cycle
  // on a large connected system such as a cloth, whose solves take many iterations), from the
  // best guess in the span of the last two steps' Δv (filtered) instead: the least A-norm error,
  // Δv0 = c1 Δv(n-1) + c2 Δv(n-2) with (Dᵀ A D) c = Dᵀ S b, D = [Δv(n-1) Δv(n-2)] (Fischer 1998,
  // "Projection techniques for iterative solution of Ax = b with successive right-hand sides",
  // CMAME 163: 193–204); with one step behind, the best multiple of Δv(n-1). It contains the
  // extrapolation and is never worse than it in A-norm; costs two products A·p (their sum gives
  // the first residual, so one more than the extrapolation: not worth it where CG needs only a
  // few iterations). Either guess is dropped for zero in a step where its residual is larger
  // than |S b|.
  std::vector<std::vector<double>> history() const override { return {dvPrev_, dvPrev2_}; }
  void restoreHistory(const std::vector<std::vector<double>>& h) override {
    dvPrev_ = h.size() > 0 ? h[0] : std::vector<double>{};
    dvPrev2_ = h.size() > 1 ? h[1] : std::vector<double>{};
  }
  void setWarmStart(bool on) { warmStart_ = on; }
  bool warmStart() const { return warmStart_; }
  // The multilevel preconditioner's coarse level sizes (nodes) at the last step; empty if unused.
  std::vector<std::size_t> levelSizes() const {
    return useMultilevel_ || useVCycle_ ? multilevel_.levelSizes() : std::vector<std::size_t>{};
  }

 private:
  // The parts of step(), in order (implicit_euler.cpp).
  static ImplicitSystem& implicitSystemOf(OdeSystem& base);
  void resize(ImplicitSystem& sys);
  void rightHandSide(ImplicitSystem& sys, double h, const double* v0);  // bRaw_, b_
  void preparePreconditioner(ImplicitSystem& sys);                      // useBlockJacobi_, ...
  bool preparedBlockJacobi(ImplicitSystem& sys);                        // ... and the levels
  enum class Guess;
  Guess startingGuess(ImplicitSystem& sys, double h);  // dv_ (and for Projected, r_)
  void extrapolatedGuess(ImplicitSystem& sys);         // dv_ = 2 Δv(n-1) - Δv(n-2) or Δv(n-1)
  bool projectedGuess(ImplicitSystem& sys, double h);  // dv_, r_; false: none (dv_ = 0)
  // The coefficients c of the projected guess from the Gram matrix Dᵀ A D and Dᵀ S b of the
  // last `count` (1 or 2) steps' Δv; false: no usable direction (then the guess is zero).
  static bool projection(const double g[3], const double db[2], int count, double c[2]);
  void solveCrossings(ImplicitSystem& sys, double h, const double* x0, const double* v0);

  // A·p = M p - h ∂f/∂v p - h² ∂f/∂x p, filtered (ImplicitSystem::filter, B&W's S).
  void applyMatrix(ImplicitSystem& sys, double h, const double* p, double* out);
  // z = the preconditioner applied to r (block Jacobi, plus the coarse levels, when this step
  // has them, else M⁻¹), filtered.
  void precondition(const ImplicitSystem& sys, const double* r, double* z) const;
  // Preconditioned CG on A Δv = S b from dv_: zero, the extrapolated warm start (Warm) or the
  // projected one (Projected: r_ already holds its residual), either dropped for zero when its
  // residual is larger than b's, or a first guess whose constrained components are final
  // (Constrained); false when b is not finite (then Δv carries the NaN on).
  enum class Guess { Zero, Warm, Projected, Constrained };
  // A guess made from the last steps' Δv (extrapolated or projected), which may be worse than 0.
  static bool fromLastSteps(Guess g) { return g == Guess::Warm || g == Guess::Projected; }
  bool solve(ImplicitSystem& sys, double h, Guess guess);
  // r_ = S (b - A dv_) for a first guess (Projected: from projectedGuess); false: a Warm or
  // Projected guess was no better than zero, and dv_ = 0, r_ = b instead.
  bool residualOfGuess(ImplicitSystem& sys, double h, Guess guess, double bNorm);
  // CG iterations from r_ and dv_ until |r| <= goal or the cap; returns how many, and in
  // converged whether it reached the goal.
  int iterate(ImplicitSystem& sys, double h, double goal, bool fromGuess, bool& converged);
  double dotChunked(const double* a, const double* b);  // aᵀb over n3_ (cg_reductions.h)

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
  bool linearised_ = false;      // this step uses the system's cached linearisation
  bool useBlockJacobi_ = false;  // this step preconditions by blockJacobi_ (else M⁻¹)
  bool useMultilevel_ = false;   // ... plus multilevel_'s coarse levels
  bool useVCycle_ = false;       // this step preconditions by multilevel_'s V-cycle alone
  bool levelBlocks_ = false;     // ... by multilevel_'s block Jacobi (hybrid), not blockJacobi_
  BlockJacobi blockJacobi_;
  MultilevelPreconditioner multilevel_;
  std::vector<double> dvPrev_, dvPrev2_;  // the last two steps' Δv: the next solve's first guess
  std::vector<double> d1_, d2_, q2_;      // them filtered, and A·d2 (A·d1 in q_)
  std::vector<double> partial_;           // the chunk sums of a reduction (cg::chunkedSum)
};

}  // namespace partsim
