// constraints.h — constrained particles (Witkin & Baraff, "Constrained Dynamics", SIGGRAPH
// course notes): each constraint is a function C(x) = 0 of the particles' positions, and a
// constraint force Ĉ = Jᵀλ keeps it there, J = ∂C/∂x. Three kinds, each one or two rows
// (scalar constraints):
//   rod    |x_a − x_b| = L                           one row
//   pivot  |x_a − p| = L (a pendulum's string)       one row
//   wire   |x_a − c| = R and n·(x_a − c) = 0         two rows: a bead on a circle
// A distance row is written C = (|d|² − L²) / (2L), d the rod vector: the notes' squared form
// (C = ½(x·x − 1) for the bead), scaled by 1/L so that C ≈ |d| − L in metres, J = dᵀ/L and λ
// is in newtons (the rod's tension is −λ).
//
// Two methods keep them:
//   lagrange    inside every force evaluation (ParticleSystem::computeForces, after every
//               other force, so Q = the accumulators), the multipliers from the notes' eq. (11)
//               with feedback (§8): J W Jᵀ λ = −J̇ẋ − J W Q − ks C − kd Ċ, solved directly in
//               linear time where the constraints form a forest (sim/constraint_tree.h,
//               Baraff 1996), else by Jacobi-preconditioned conjugate gradients on the
//               matrix-free product J (W (Jᵀ p)); the force Jᵀλ is added to the accumulators.
//               Every explicit integrator then works unchanged.
//   projection  after each step (World::postStep), positions then velocities are projected
//               back (SHAKE/RATTLE-style, by Gauss–Seidel sweeps over the rows): each distance
//               row moves its particles along d, mass-weighted, to |d| = L, each plane row moves
//               the bead onto the plane; then each row's Ċ = J v is removed, v += W Jᵀ μ.
// Limits: CG solves J W Jᵀ λ = b, which is singular for redundant constraints (loops of rods);
// CG still converges there when b is consistent, but slowly. No constraint may act on a pinned
// particle (W = 0; the scene parser refuses it: a pivot anchors to a fixed point instead).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sim/constraint_tree.h"
#include "sim/params.h"

namespace partsim {

class ParticleSystem;

const char* constraintTypeName(ConstraintType type);  // "rod", "pivot", "wire"

// The largest violation seen over a run, for one constraint type (the run summary).
struct ConstraintStats {
  std::size_t count = 0;  // constraints of this type
  double maxC = 0.0;      // largest |C|, m (distance rows: ||d| − L|)
  double maxCdot = 0.0;   // largest |Ċ|, m/s
};

class Constraints {
 public:
  Constraints(std::vector<ConstraintDef> defs, ConstraintParams params);

  ConstraintMethod method() const { return params_.method; }
  const ConstraintParams& params() const { return params_; }
  const std::vector<ConstraintDef>& defs() const { return defs_; }

  // lagrange: solves for λ at the current x, v and accumulators ps.f (every other force
  // already in them) and adds Jᵀλ into ps.f. Does nothing under projection.
  void applyForces(ParticleSystem& ps);
  // After a step: projection projects positions, then velocities; both methods then record
  // the largest |C| and |Ċ| per type (stats()).
  void afterStep(ParticleSystem& ps);

  // Projects positions, then velocities, onto the constraints (the initial state), with no
  // statistics recorded.
  void settle(ParticleSystem& ps);

  // The multipliers of the last solve, one per row, in definition order (a wire has two:
  // sphere, then plane). A rod's or pivot's tension is −λ (N).
  const std::vector<double>& multipliers() const { return lambda_; }
  // The current largest |C| (m) and |Ċ| (m/s) of type `type` (-1: over all types).
  double violation(const ParticleSystem& ps, int type = -1) const;
  double velocityViolation(const ParticleSystem& ps, int type = -1) const;

  const std::array<ConstraintStats, kConstraintTypes>& stats() const { return stats_; }
  // The run summary's lines: per declared type its count and largest |C| and |Ċ| over the run,
  // then the solver's iterations.
  std::vector<std::string> summaryLines() const;
  bool direct() const { return tree_ != nullptr; }        // lagrange solved directly, not by CG
  long long solves() const { return solves_; }            // CG solves or projection passes
  long long iterations() const { return iterations_; }    // CG iterations or sweeps, in total
  int mostIterations() const { return mostIterations_; }  // in one solve or pass
  double seconds = 0.0;                                   // wall time, for the summary

 private:
  enum class RowKind : std::uint8_t { Distance, Anchor, Plane };
  struct Row {
    RowKind kind;
    ConstraintType type;  // the constraint it belongs to
    std::size_t a, b;     // b: Distance only
    double p[3];          // Anchor: the fixed point; Plane: a point of the plane
    double n[3];          // Plane: its unit normal
    double length;        // Distance, Anchor: L
  };
  // Row r's rod vector d (Distance: x_a − x_b, Anchor: x_a − p, Plane: n) and its relative
  // velocity u (v_a − v_b, v_a, v_a).
  void rowVectors(const ParticleSystem& ps, const Row& r, double* d, double* u) const;
  double rowC(const ParticleSystem& ps, const Row& r) const;     // ||d| − L| or n·(x − p), m
  double rowCdot(const ParticleSystem& ps, const Row& r) const;  // d̂·u or n·v, m/s
  // out = J W Jᵀ p (rows), using jac_ (row r's gradient on particle a; on b it is minus that).
  void product(const ParticleSystem& ps, const double* p, double* out);
  int solve(const ParticleSystem& ps);  // CG on lambda_, rhs_; returns its iterations
  // Gauss–Seidel sweeps of fix(row) (which corrects a row, returning how far off it was).
  template <class Fix>
  void sweepUntilWithin(Fix&& fix);
  void projectPositions(ParticleSystem& ps);
  void projectVelocities(ParticleSystem& ps);
  void record(const ParticleSystem& ps);

  std::vector<ConstraintDef> defs_;
  ConstraintParams params_;
  std::vector<Row> rows_;
  std::array<ConstraintStats, kConstraintTypes> stats_{};
  long long solves_ = 0, iterations_ = 0;
  int mostIterations_ = 0;
  // Scratch of one solve (not state: every solve starts from λ = 0).
  std::vector<double> jac_, rhs_, lambda_, diag_, r_, z_, p_, ap_, force_;
  std::vector<double> accel_;  // per row: c = −J̇ẋ − ks C − kd Ċ (the direct solve's)
  // The direct solve, where the constraints form a forest and params.direct (null: CG).
  std::unique_ptr<ConstraintTree> tree_;
};

}  // namespace partsim
