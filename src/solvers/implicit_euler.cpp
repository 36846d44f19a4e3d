// implicit_euler.cpp — Baraff & Witkin, "Large Steps in Cloth Simulation" (1998), eq. (6) in
// its mass-matrix form: one Newton step of backward Euler, linearised at (x0, v0),
//   A Δv = b,   A = M - h ∂f/∂v - h² ∂f/∂x,   b = h (f0 + h ∂f/∂x v0),
//   v1 = v0 + Δv,   x1 = x0 + h v1,
// solved by their modified preconditioned conjugate gradients (section 5.3) on the filtered
// system: S (ImplicitSystem::filter) removes from b, every residual, preconditioned residual
// and product A·p the components the particles are not free to change (all three of a pinned
// particle, the contact normal of one pressed against a collider), so their Δv there is 0.
// First order; unconditionally stable on linear damped springs (it damps, never gains).
//
// How:
// - A is symmetric positive definite for every h > 0 (M plus the forces' Jacobians in their
//   symmetric, negative semi-definite form: sim/forces/spring.h, drag -k I), which CG needs;
//   dividing by M would lose the symmetry. Forces without Jacobians (attraction, fields,
//   contact forces) enter through f0 only: they are treated explicitly.
// - Matrix-free: CG needs only A·p, from the forces' linearisation cached once per step
//   (ImplicitSystem::prepareSystem, systemProduct), else from jacobianProducts. Nothing is
//   assembled, nothing rebuilt when emitters add or remove particles.
// - Preconditioner P, applied as S P S ([solver] cg_preconditioner): the mass diagonal M⁻¹,
//   block Jacobi (block_jacobi.h), or multilevel, hybrid or v-cycle (multilevel_preconditioner.h:
//   aggregation levels added, V-cycled below the particles, or V-cycled from the particles); all
//   but the first need the cached linearisation, else M⁻¹. All converge to the same Δv.
// - First guess (section 5.3; [solver] cg_warm_start): the last step's Δv, or from the second
//   step on 2 Δv(n-1) - Δv(n-2), filtered; where the preconditioner has coarse levels, the Δv of
//   least A-norm error in the span of the last two (Fischer 1998, implicit_euler.h). Dropped
//   for zero where its residual is larger than zero's. The tolerance stays relative to |S b|, not
//   to the guess's residual, so a good guess stops CG sooner without loosening the goal.
// - Collisions inside the solve (section 6): particles that Δv carries into a collider get
//   their normal velocity prescribed (ImplicitSystem::constrainCrossings, the z of 5.3) and the
//   system is solved again from that Δv, for a few rounds.
// - Stops when |r| <= cgTolerance·|b| (the unpreconditioned residual, Euclidean norm) or after
//   cgMaxIterations. Inner products: cg_reductions.h.
// Limits: first order, so it damps; CG's iterations grow with stiffness and size; a solve that
// stops short is counted (cgUnconverged) and reported, never thrown. Measurements and tuning
// notes: docs/notes-solvers.md.
#include "solvers/implicit_euler.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/parallel.h"
#include "solvers/cg_reductions.h"
#include "solvers/eigen_view.h"
#include "solvers/registry.h"

namespace partsim {

ImplicitEuler::Preconditioner ImplicitEuler::preconditionerFromName(const std::string& name) {
  const std::vector<std::string>& names = cgPreconditionerNames();
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<Preconditioner>(i);
  throw InputError("implicit-euler: unknown CG preconditioner \"" + name +
                   "\" (mass, block-jacobi, multilevel, hybrid or v-cycle)");
}

void ImplicitEuler::setPreconditioner(Preconditioner p) {
  preconditioner_ = p;
  using Cycle = MultilevelPreconditioner::Cycle;
  multilevel_.setCycle(p == Preconditioner::VCycle   ? Cycle::VCycle
                       : p == Preconditioner::Hybrid ? Cycle::Hybrid
                                                     : Cycle::Additive);
}

ImplicitEuler::ImplicitEuler(const IntegratorOptions& options)
    : tolerance_(options.cgTolerance),
      maxIterations_(std::max(1, options.cgMaxIterations)),
      warmStart_(options.cgWarmStart) {
  setPreconditioner(preconditionerFromName(options.cgPreconditioner));
}

// ---- the step: eq. (6), then x1 = x0 + h v1 ------------------------------------------------

void ImplicitEuler::step(OdeSystem& base, double h) {
  ImplicitSystem& sys = implicitSystemOf(base);
  resize(sys);
  sys.clearConstraints();
  sys.getState(s_.data());  // (x0, v0)
  const double* x0 = s_.data();
  const double* v0 = s_.data() + n3_;
  rightHandSide(sys, h, v0);
  preparePreconditioner(sys);
  const bool finite = solve(sys, h, startingGuess(sys, h));
  if (finite) solveCrossings(sys, h, x0, v0);
  sys.clearConstraints();
  if (linearised_) {
    dvPrev2_.swap(dvPrev_);
    dvPrev_ = dv_;
  }
  // v1 = v0 + Δv, x1 = x0 + h v1 (over the start state in s_).
  auto x = eig::view(s_.data(), n3_), v = eig::view(s_.data() + n3_, n3_);
  v += eig::view(dv_);
  x += h * v;
  sys.setState(s_.data(), sys.time() + h);
}

ImplicitSystem& ImplicitEuler::implicitSystemOf(OdeSystem& base) {
  auto* sys = dynamic_cast<ImplicitSystem*>(&base);
  if (!sys)
    throw RunError(
        "integrator implicit-euler needs a particle system with forces and their Jacobians "
        "(x, v and masses); this system does not provide them (a first-order system such as "
        "velocity fields): choose another integrator");
  if (sys->dim() != 6 * sys->particleCount())
    throw RunError("implicit-euler: state is not [x | v] of 3n each");
  return *sys;
}

void ImplicitEuler::resize(ImplicitSystem& sys) {
  n3_ = 3 * sys.particleCount();
  s_.resize(2 * n3_);
  for (auto* a : {&f0_, &bRaw_, &b_, &dv_, &r_, &z_, &p_, &q_, &hp_, &h2p_, &x1_, &d1_, &d2_, &q2_})
    a->resize(n3_);
  mass_ = sys.masses();
  invMass_ = sys.inverseMasses();
}

void ImplicitEuler::rightHandSide(ImplicitSystem& sys, double h, const double* v0) {
  // b = h (f0 + h ∂f/∂x v0) at the start-of-step state; the linearisation, and ∂f/∂x v0 in the
  // same pass where the system can (else apart). bRaw_ keeps b unfiltered for solveCrossings.
  linearised_ = sys.forceEvalAndPrepare(h, f0_.data(), bRaw_.data());
  ++derivEvals_;
  if (!linearised_) sys.jacobianProducts(v0, nullptr, bRaw_.data());
  auto b = eig::view(bRaw_);
  b = h * (eig::view(f0_) + h * b);
  b_ = bRaw_;
  sys.filter(b_.data());
}

void ImplicitEuler::preparePreconditioner(ImplicitSystem& sys) {
  // What the scene asked for, as far as the system provides it: multilevel and hybrid need
  // block Jacobi, which needs the cached linearisation; v-cycle needs the linearisation and the
  // graph of A (else it is block Jacobi); else the masses.
  useBlockJacobi_ = preparedBlockJacobi(sys);
  blockJacobiSolves_ += useBlockJacobi_ || useVCycle_;
}

bool ImplicitEuler::preparedBlockJacobi(ImplicitSystem& sys) {
  // hybrid and v-cycle take the particles' blocks from the graph of A, with their levels.
  const bool levels =
      (preconditioner_ == Preconditioner::Hybrid || preconditioner_ == Preconditioner::VCycle) &&
      linearised_ && multilevel_.prepare(sys);
  useVCycle_ = levels && preconditioner_ == Preconditioner::VCycle;
  levelBlocks_ = levels && preconditioner_ == Preconditioner::Hybrid;
  if (levels) {
    useMultilevel_ = levelBlocks_;
    return levelBlocks_;
  }
  const bool blocks =
      preconditioner_ != Preconditioner::Mass && linearised_ && blockJacobi_.prepare(sys);
  useMultilevel_ =
      blocks && preconditioner_ == Preconditioner::Multilevel && multilevel_.prepare(sys);
  return blocks;
}

ImplicitEuler::Guess ImplicitEuler::startingGuess(ImplicitSystem& sys, double h) {
  // From the last steps' Δv when the system is the same size (consecutive steps of a cloth
  // change Δv little), else from 0.
  const bool warm = warmStart_ && linearised_ && dvPrev_.size() == n3_;
  if (!warm) {
    std::fill(dv_.begin(), dv_.end(), 0.0);
    return Guess::Zero;
  }
  if (useMultilevel_ || useVCycle_) return projectedGuess(sys, h) ? Guess::Projected : Guess::Zero;
  extrapolatedGuess(sys);
  return Guess::Warm;
}

void ImplicitEuler::extrapolatedGuess(ImplicitSystem& sys) {
  dv_ = dvPrev_;
  if (dvPrev2_.size() == n3_) eig::view(dv_) += eig::view(dvPrev_) - eig::view(dvPrev2_);
  sys.filter(dv_.data());  // the constraints may have changed (contacts)
}

bool ImplicitEuler::projectedGuess(ImplicitSystem& sys, double h) {
  // D = [d1 d2], the last two Δv filtered by this step's constraints (contacts may have
  // changed); q_ = A d1, q2_ = A d2 (filtered), the Gram matrix Dᵀ A D and Dᵀ S b.
  std::fill(dv_.begin(), dv_.end(), 0.0);
  const int count = dvPrev2_.size() == n3_ ? 2 : 1;
  d1_ = dvPrev_;
  sys.filter(d1_.data());
  applyMatrix(sys, h, d1_.data(), q_.data());
  double g[3] = {dotChunked(d1_.data(), q_.data()), 0.0, 0.0};  // d1ᵀAd1, d1ᵀAd2, d2ᵀAd2
  double db[2] = {dotChunked(d1_.data(), b_.data()), 0.0};
  if (count == 2) {
    d2_ = dvPrev2_;
    sys.filter(d2_.data());
    applyMatrix(sys, h, d2_.data(), q2_.data());
    g[1] = dotChunked(d1_.data(), q2_.data());
    g[2] = dotChunked(d2_.data(), q2_.data());
    db[1] = dotChunked(d2_.data(), b_.data());
  }
  double c[2];
  if (!projection(g, db, count, c)) return false;
  // Δv0 = c1 d1 + c2 d2 and its residual r = S b - (c1 A d1 + c2 A d2), without another product.
  const auto d1 = eig::view(d1_), q1 = eig::view(q_);
  if (c[1] == 0.0) {
    eig::assignParallel(eig::view(dv_), c[0] * d1, cg::kGrainDoubles);
    eig::assignParallel(eig::view(r_), eig::view(b_) - c[0] * q1, cg::kGrainDoubles);
  } else {
    const auto d2 = eig::view(d2_), q2 = eig::view(q2_);
    eig::assignParallel(eig::view(dv_), c[0] * d1 + c[1] * d2, cg::kGrainDoubles);
    eig::assignParallel(eig::view(r_), eig::view(b_) - (c[0] * q1 + c[1] * q2), cg::kGrainDoubles);
  }
  return true;
}

bool ImplicitEuler::projection(const double g[3], const double db[2], int count, double c[2]) {
  // Solves the 2 × 2 system [g0 g1; g1 g2] c = db by Cramer's rule; where d2 adds (almost)
  // nothing to d1 (the Gram determinant below 1e-8 of g0 g2: nearly parallel) or there is
  // only d1, the best multiple of d1 alone. A is positive definite, so g0 > 0 unless d1 = 0.
  c[0] = c[1] = 0.0;
  if (count == 2) {
    const double det = g[0] * g[2] - g[1] * g[1];
    if (det > 1e-8 * g[0] * g[2]) {
      c[0] = (db[0] * g[2] - db[1] * g[1]) / det;
      c[1] = (g[0] * db[1] - g[1] * db[0]) / det;
      return std::isfinite(c[0]) && std::isfinite(c[1]);
    }
  }
  if (!(g[0] > 0.0)) return false;
  c[0] = db[0] / g[0];
  return std::isfinite(c[0]);
}

void ImplicitEuler::solveCrossings(ImplicitSystem& sys, double h, const double* x0,
                                   const double* v0) {
  // A few rounds, since the constrained particles hold back their neighbours, which may then
  // cross too; whatever still crosses after them is put back by the collision pass.
  constexpr int kConstraintRounds = 4;
  for (int round = 0; round < kConstraintRounds; ++round) {
    eig::view(x1_) = eig::view(x0, n3_) + h * (eig::view(v0, n3_) + eig::view(dv_));
    const std::size_t added = sys.constrainCrossings(x1_.data(), h, dv_.data());
    if (added == 0) break;
    constrained_ += static_cast<long long>(added);
    ++constrainedSolves_;
    b_ = bRaw_;
    sys.filter(b_.data());
    if (useBlockJacobi_ || useVCycle_)  // the constrained particles' blocks are now filtered
      useBlockJacobi_ = preparedBlockJacobi(sys);
    solve(sys, h, Guess::Constrained);
  }
}

// ---- A·p and the preconditioner ------------------------------------------------------------

void ImplicitEuler::applyMatrix(ImplicitSystem& sys, double h, const double* p, double* out) {
  if (linearised_) {  // the forces' cached linearisation (ImplicitSystem::prepareSystem)
    sys.systemProduct(p, out);
    sys.filter(out);
    return;
  }
  const std::size_t n = n3_ / 3;
  const auto pv = eig::view(p, n3_);
  eig::view(hp_) = h * pv;
  eig::view(h2p_) = h * h * pv;
  sys.jacobianProducts(h2p_.data(), hp_.data(), out);  // out = h² ∂f/∂x p + h ∂f/∂v p
  auto a = eig::perParticle(out, n);
  a = eig::perParticle(p, n) * eig::view(mass_, n).asDiagonal() - a;  // M p - out
  sys.filter(out);
}

void ImplicitEuler::precondition(const ImplicitSystem& sys, const double* r, double* z) const {
  if (useVCycle_) {
    multilevel_.applyVCycle(r, z);
    sys.filter(z);
    return;
  }
  if (!useBlockJacobi_) {
    const std::size_t n = n3_ / 3;  // M⁻¹ r, filtered
    eig::perParticle(z, n) = eig::perParticle(r, n) * eig::view(invMass_, n).asDiagonal();
    return;
  }
  if (levelBlocks_) {  // hybrid: z = B⁻¹ r + the coarse V-cycle's correction
    multilevel_.applyHybrid(r, z);
  } else {
    blockJacobi_.apply(r, z);
    if (useMultilevel_) multilevel_.addCorrection(r, z);
  }
  sys.filter(z);
}

// ---- modified preconditioned CG (section 5.3) ----------------------------------------------

double ImplicitEuler::dotChunked(const double* a, const double* b) {
  return cg::chunkedSum(n3_, partial_,
                        [&](std::size_t i, std::size_t e) { return cg::dot(a + i, b + i, e - i); });
}

bool ImplicitEuler::solve(ImplicitSystem& sys, double h, Guess guess) {
  const double bNorm = std::sqrt(dotChunked(b_.data(), b_.data()));
  if (fromLastSteps(guess) && bNorm == 0.0) {  // then Δv = 0 exactly (A is positive definite)
    std::fill(dv_.begin(), dv_.end(), 0.0);
    guess = Guess::Zero;
  }
  bool fromGuess = guess != Guess::Zero;
  ++solves_;
  int it = 0;
  if (!std::isfinite(bNorm)) {
    // NaN/Inf forces: pass them into the state so the blow-up guard names the particle.
    const std::size_t n = n3_ / 3;
    eig::perParticle(dv_.data(), n) =
        eig::perParticle(b_.data(), n) * eig::view(invMass_, n).asDiagonal();
  } else if (bNorm > 0.0 || fromGuess) {
    if (fromGuess) {
      fromGuess = residualOfGuess(sys, h, guess, bNorm);
    } else {
      r_ = b_;
    }
    bool converged = false;
    it = iterate(sys, h, tolerance_ * bNorm, fromGuess, converged);
    if (!converged) ++unconverged_;
  }
  iterations_ += it;
  mostIterations_ = std::max(mostIterations_, it);
  return std::isfinite(bNorm);
}

bool ImplicitEuler::residualOfGuess(ImplicitSystem& sys, double h, Guess guess, double bNorm) {
  if (guess != Guess::Projected) {  // r = S (b - A Δv0); projectedGuess has it
    r_ = b_;
    applyMatrix(sys, h, dv_.data(), q_.data());
    eig::assignParallel(eig::view(r_), eig::view(r_) - eig::view(q_), cg::kGrainDoubles);
  }
  // A warm start worse than zero (|r0| >= |b|: the motion reversed, or b fell by orders of
  // magnitude as a stiff mode died out) is dropped: else r0 = b - A Δv0 cancels, and its
  // rounding error, ~ε |A Δv0|, can lie above the goal tolerance·|b|, which CG then never
  // reaches.
  if (fromLastSteps(guess) && !(dotChunked(r_.data(), r_.data()) < bNorm * bNorm)) {
    std::fill(dv_.begin(), dv_.end(), 0.0);
    r_ = b_;
    return false;
  }
  return true;
}

int ImplicitEuler::iterate(ImplicitSystem& sys, double h, double goal, bool fromGuess,
                           bool& converged) {
  precondition(sys, r_.data(), z_.data());  // z = S P S r
  p_ = z_;
  double rz = dotChunked(r_.data(), z_.data());
  converged = fromGuess && std::sqrt(dotChunked(r_.data(), r_.data())) <= goal;
  int it = 0;
  // A stop request (Ctrl-C) ends the solve: up to cg_max_iterations on a large cloth can take
  // minutes; the World stops the run after the step.
  while (!converged && it < maxIterations_ && !sys.stopRequested()) {
    applyMatrix(sys, h, p_.data(), q_.data());  // q = S A p
    ++it;
    const double pq = dotChunked(p_.data(), q_.data());
    if (!(pq > 0.0)) break;  // not positive definite along p (or NaN): stop short
    const double alpha = rz / pq;
    // Δv += α p, r -= α q, and |r|² in the same pass.
    const double rr = cg::chunkedSum(n3_, partial_, [&](std::size_t i, std::size_t e) {
      return cg::stepAndNorm(alpha, p_.data() + i, q_.data() + i, dv_.data() + i, r_.data() + i,
                             e - i);
    });
    if (std::sqrt(rr) <= goal) {
      converged = true;
      break;
    }
    precondition(sys, r_.data(), z_.data());
    const double rzNew = dotChunked(r_.data(), z_.data());
    const double beta = rzNew / rz;
    rz = rzNew;
    eig::assignParallel(eig::view(p_), eig::view(z_) + beta * eig::view(p_), cg::kGrainDoubles);
  }
  return it;
}

std::string ImplicitEuler::statistics() const {
  std::ostringstream s;
  s << "CG " << iterations_ << " it in " << solves_ << " solves (max " << mostIterations_ << ")";
  if (constrained_ > 0)
    s << "; " << constrained_ << " collider crossings solved as constraints in "
      << constrainedSolves_ << " extra solves";
  if (unconverged_ > 0)
    s << "; WARNING: " << unconverged_ << " solves stopped above cg_tolerance " << tolerance_
      << " (cg_max_iterations " << maxIterations_ << ")";
  return s.str();
}

std::unique_ptr<Integrator> makeImplicitEuler(const IntegratorOptions& options) {
  return std::make_unique<ImplicitEuler>(options);
}

}  // namespace partsim
