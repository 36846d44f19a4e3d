#include "sim/fast/block_forces.h"

#include <algorithm>
#include <cstring>

#include "core/multiversion.h"
#include "core/stopwatch.h"
#include "sim/fast/resting_contact.h"
#include "sim/forces/unary.h"
#include "solvers/cg_reductions.h"

namespace partsim::fast {
namespace {

using Term = BlockForces::Term;
using Kind = Term::Kind;

Term fusedTermOf(const Force& force) {
  if (const auto* g = dynamic_cast<const Gravity*>(&force))
    return {Kind::Weight, {g->g()[0], g->g()[1], g->g()[2]}, 0.0};
  if (const auto* d = dynamic_cast<const ViscousDrag*>(&force))
    return {Kind::Drag, {0.0, 0.0, 0.0}, d->k()};
  return {};
}

// One force's fused term on one force component: exactly what its applyRange does to it.
template <Kind K>
inline double fusedTerm(double f, double m, double v, const Term& t, int c) {
  if constexpr (K == Kind::Weight) return f + m * t.g[c];  // Gravity: f += m g
  return f - t.k * v;                                      // ViscousDrag: f -= k v
}

// What the fused loop writes: the forces, the accelerations f · (1/m), or symplectic Euler's
// update of x and v with those accelerations (v += h a; x += h v, as
// solvers/fast/symplectic_euler_in_place.cpp does it, per component in that order).
enum class Out { Forces, Accel, Step };

// The fused loop for forces of kinds K0 (and K1 unless None): per component, the cleared
// accumulator and each force's term in order; then what O asks for into out (Step: into v
// and x, out unused). Each component's force reads only its own v, so the update may follow
// it in the same iteration.
template <Kind K0, Kind K1, Out O>
PARTSIM_MULTIVERSION void fusedLoop(const double* __restrict m, const double* __restrict w,
                                    double* __restrict v, double* __restrict x, double h,
                                    const Term& t0, const Term& t1, std::size_t n,
                                    double* __restrict out) {
  for (std::size_t i = 0; i < n; ++i) {
    const double mi = m[i], wi = w[i];
    for (int c = 0; c < 3; ++c) {
      double f = 0.0;
      f = fusedTerm<K0>(f, mi, v[3 * i + c], t0, c);
      if constexpr (K1 != Kind::None) f = fusedTerm<K1>(f, mi, v[3 * i + c], t1, c);
      if constexpr (O == Out::Forces) out[3 * i + c] = f;
      if constexpr (O == Out::Accel) out[3 * i + c] = f * wi;
      if constexpr (O == Out::Step) {
        const double a = f * wi;
        v[3 * i + c] += h * a;
        x[3 * i + c] += h * v[3 * i + c];
      }
    }
  }
}

template <Out O>
void fusedDispatch(const std::vector<Term>& terms, const double* m, const double* w, double* v,
                   double* x, double h, std::size_t n, double* out) {
  const Term& t0 = terms[0];
  const Term& t1 = terms.size() > 1 ? terms[1] : terms[0];
  const Kind k0 = t0.kind, k1 = terms.size() > 1 ? t1.kind : Kind::None;
  if (k0 == Kind::Weight && k1 == Kind::Drag)
    fusedLoop<Kind::Weight, Kind::Drag, O>(m, w, v, x, h, t0, t1, n, out);
  else if (k0 == Kind::Drag && k1 == Kind::Weight)
    fusedLoop<Kind::Drag, Kind::Weight, O>(m, w, v, x, h, t0, t1, n, out);
  else if (k0 == Kind::Weight && k1 == Kind::Weight)
    fusedLoop<Kind::Weight, Kind::Weight, O>(m, w, v, x, h, t0, t1, n, out);
  else if (k0 == Kind::Drag && k1 == Kind::Drag)
    fusedLoop<Kind::Drag, Kind::Drag, O>(m, w, v, x, h, t0, t1, n, out);
  else if (k0 == Kind::Weight)
    fusedLoop<Kind::Weight, Kind::None, O>(m, w, v, x, h, t0, t1, n, out);
  else
    fusedLoop<Kind::Drag, Kind::None, O>(m, w, v, x, h, t0, t1, n, out);
}

// The change of World::energy of particles [0, n) (masses m, g the sum of the gravity forces'
// accelerations) from state (x0, v0) to (x1, v1): Σ ½ m (|v1|² - |v0|²) - m g·(x1 - x0). A
// pinned particle moves in neither state: it adds nothing.
double energyChangeOf(const double* m, const double* g, const double* x0, const double* v0,
                      const double* x1, const double* v1, std::size_t n) {
  constexpr std::size_t kGroup = 16;  // groups the pass left as they were add nothing
  double change = 0.0;
  for (std::size_t b = 0; b < n; b += kGroup) {
    const std::size_t e = std::min(n, b + kGroup), bytes = 3 * (e - b) * sizeof(double);
    if (std::memcmp(x0 + 3 * b, x1 + 3 * b, bytes) == 0 &&
        std::memcmp(v0 + 3 * b, v1 + 3 * b, bytes) == 0)
      continue;
    for (std::size_t i = b; i < e; ++i) {
      double kinetic = 0.0, potential = 0.0;
      for (std::size_t j = 3 * i; j < 3 * i + 3; ++j) {
        kinetic += v1[j] * v1[j] - v0[j] * v0[j];
        potential += g[j - 3 * i] * (x1[j] - x0[j]);
      }
      change += m[i] * (0.5 * kinetic - potential);
    }
  }
  return change;
}

}  // namespace

bool rangeEnergy(const ParticleSystem& ps) {
  return std::all_of(ps.forces().begin(), ps.forces().end(), [](const auto& force) {
    return !force->hasPotential() || dynamic_cast<const Gravity*>(force.get()) != nullptr;
  });
}

bool fusedForcesOnly(const ParticleSystem& ps) {
  const auto& forces = ps.forces();
  return !forces.empty() && forces.size() <= 2 &&
         std::all_of(forces.begin(), forces.end(),
                     [](const auto& force) { return fusedTermOf(*force).kind != Kind::None; });
}

BlockForces::BlockForces(ParticleSystem& ps) : ps_(ps) {
  for (const auto& force : ps.forces()) {
    forces_.push_back(dynamic_cast<PerParticleForce*>(force.get()));
    terms_.push_back(fusedTermOf(*force));
    if (const auto* g = dynamic_cast<const Gravity*>(force.get()))
      gravity_.push_back(g->g().data());
  }
  fusable_ = fusedForcesOnly(ps);
}

bool BlockForces::fused(std::size_t begin, std::size_t end, FusedOut what, double h, double* out,
                        double* seconds) {
  if (!fusable_) return false;
  const double start = seconds ? Stopwatch::now() : 0.0;
  const double* m = ps_.mass.data() + begin;
  const double* w = ps_.invMass.data() + begin;
  double* vs = ps_.v.data() + 3 * begin;
  double* xs = ps_.x.data() + 3 * begin;
  const std::size_t n = end - begin;
  if (what == FusedOut::Forces)
    fusedDispatch<Out::Forces>(terms_, m, w, vs, xs, h, n, out);
  else if (what == FusedOut::Accel)
    fusedDispatch<Out::Accel>(terms_, m, w, vs, xs, h, n, out);
  else
    fusedDispatch<Out::Step>(terms_, m, w, vs, xs, h, n, out);
  const std::size_t nf = forces_.size();
  if (seconds) {
    const double share = (Stopwatch::now() - start) / static_cast<double>(nf);
    for (std::size_t k = 0; k < nf; ++k) seconds[k] += share;
  }
  if (begin == 0)
    for (auto* force : forces_) ++force->calls;
  return true;
}

bool BlockForces::fusedAccel(std::size_t begin, std::size_t end, double* a, double* seconds) {
  if (!fusable_ || restingIn(begin, end)) return false;
  return fused(begin, end, FusedOut::Accel, 0.0, a, seconds);
}

bool BlockForces::fusedStep(std::size_t begin, std::size_t end, double h, double* seconds) {
  if (!fusable_ || restingIn(begin, end)) return false;
  return fused(begin, end, FusedOut::Step, h, nullptr, seconds);
}

bool BlockForces::restingIn(std::size_t begin, std::size_t end) const {
  return ps_.contactsEnabled && std::memchr(ps_.resting.data() + begin, 1, end - begin) != nullptr;
}

double BlockForces::power(std::size_t begin, std::size_t end, double t) {
  return forcePower(begin, end, t) + contactPower(begin, end, t);
}

double BlockForces::dragPower(double speed2) const {
  double power = 0.0;  // gravity is conservative, drag's power is -k |v|²
  for (const Term& term : terms_)
    if (term.kind == Kind::Drag) power -= term.k * speed2;
  return power;
}

double BlockForces::forcePower(std::size_t begin, std::size_t end, double t) {
  // PerParticleForce::nonConservativePower, restricted to the range.
  // A pinned particle's v is 0 (ParticleSystem::add; no force or collider moves it): it
  // adds nothing, as the reference's skip of it does.
  const double* v = ps_.v.data();
  if (fusable_) return dragPower(cg::dot(v + 3 * begin, v + 3 * begin, 3 * (end - begin)));
  double f[3 * kTile];
  double power = 0.0;
  for (std::size_t b = begin; b < end; b += kTile) {
    const std::size_t e = std::min(end, b + kTile), n = e - b;
    for (const PerParticleForce* force : forces_) {
      if (force->conservative()) continue;
      std::fill(f, f + 3 * n, 0.0);
      force->applyRange(ps_, b, e, t, f);
      power += cg::dot(f, v + 3 * b, 3 * n);
    }
  }
  return power;
}

double BlockForces::contactPower(std::size_t begin, std::size_t end, double t) {
  // ParticleSystem::contactPower restricted to the range: the forces with the contact forces
  // minus without them, the flags the contact forces set put back.
  if (!ps_.contactsEnabled) return 0.0;
  double f[3 * kTile], without[3 * kTile];
  std::uint8_t pressed[kTile], sticking[kTile];
  double power = 0.0;
  for (std::size_t b = begin; b < end; b += kTile) {
    const std::size_t e = std::min(end, b + kTile), n = e - b;
    if (fusable_ && ps_.moreContacts.empty()) {  // each resting particle's force on its own
      power += contactPowerWith(ps_, b, e, [&](std::size_t i, double* fi) { fusedForce(i, fi); });
      continue;
    }
    // A particle at rest (v = 0) gets no power from its contact force: only tiles with a
    // resting particle in motion are evaluated.
    if (!restingInMotion(b, e)) continue;
    if (fusable_) {
      fusedDispatch<Out::Forces>(terms_, ps_.mass.data() + b, ps_.invMass.data() + b,
                                 ps_.v.data() + 3 * b, nullptr, 0.0, n, f);
    } else {
      std::fill(f, f + 3 * n, 0.0);
      for (const PerParticleForce* force : forces_) force->applyRange(ps_, b, e, t, f);
    }
    if (ps_.moreContacts.empty()) {  // one surface per particle: f is left as it is
      power += fast::contactPower(ps_, b, e, f);
      continue;
    }
    std::copy_n(f, 3 * n, without);
    std::copy_n(ps_.pressed.data() + b, n, pressed);
    std::copy_n(ps_.sticking.data() + b, n, sticking);
    ps_.applyContactForces(b, e, f);
    std::copy_n(pressed, n, ps_.pressed.data() + b);
    std::copy_n(sticking, n, ps_.sticking.data() + b);
    for (std::size_t k = 0; k < 3 * n; ++k) f[k] -= without[k];
    power += cg::dot(f, ps_.v.data() + 3 * b, 3 * n);
  }
  return power;
}

void BlockForces::fusedForce(std::size_t i, double* fi) const {
  // The fused loop's operations for one particle (fusedLoop without the gather).
  const double m = ps_.mass[i];
  for (std::size_t c = 0; c < 3; ++c) {
    double f = 0.0;
    for (const Term& term : terms_)
      f = term.kind == Kind::Weight ? f + m * term.g[c] : f - term.k * ps_.v[3 * i + c];
    fi[c] = f;
  }
}

bool BlockForces::restingInMotion(std::size_t begin, std::size_t end) const {
  const std::uint8_t* r = ps_.resting.data();
  const double* v = ps_.v.data();
  bool moving = false;
  for (std::size_t i = begin; i < end; ++i)
    moving |= r[i] != 0 && (v[3 * i] != 0.0 || v[3 * i + 1] != 0.0 || v[3 * i + 2] != 0.0);
  return moving;
}

double BlockForces::beginCollisions(std::size_t begin, std::size_t end, double t, bool keep) {
  if (keep) {
    const std::size_t n3 = 3 * (end - begin);
    x0_.assign(ps_.x.data() + 3 * begin, ps_.x.data() + 3 * begin + n3);
    v0_.assign(ps_.v.data() + 3 * begin, ps_.v.data() + 3 * begin + n3);
  }
  return power(begin, end, t);
}

BlockForces::CollisionTerms BlockForces::endCollisions(std::size_t begin, std::size_t end, double t,
                                                       bool kept) {
  CollisionTerms out;
  if (kept) {
    double g[3];
    gravity(g);
    out.change = energyChangeOf(ps_.mass.data() + begin, g, x0_.data(), v0_.data(),
                                ps_.x.data() + 3 * begin, ps_.v.data() + 3 * begin, end - begin);
  }
  out.after = power(begin, end, t);
  return out;
}

void BlockForces::gravity(double* g) const {
  g[0] = g[1] = g[2] = 0.0;
  for (const double* gk : gravity_)
    for (int c = 0; c < 3; ++c) g[c] += gk[c];
}

void BlockForces::forces(std::size_t begin, std::size_t end, double t, double* fBlock,
                         double* seconds) {
  if (fused(begin, end, FusedOut::Forces, 0.0, fBlock, seconds)) {  // clear + forces in one loop
    if (ps_.contactsEnabled) contacts(begin, end, fBlock);
    return;
  }
  std::fill(fBlock, fBlock + 3 * (end - begin), 0.0);
  for (std::size_t k = 0; k < forces_.size(); ++k) {
    if (seconds) {
      Stopwatch sw;
      forces_[k]->applyRange(ps_, begin, end, t, fBlock);
      seconds[k] += sw.seconds();
    } else {
      forces_[k]->applyRange(ps_, begin, end, t, fBlock);
    }
    if (begin == 0) ++forces_[k]->calls;
  }
  if (ps_.contactsEnabled) contacts(begin, end, fBlock);
}

void BlockForces::contacts(std::size_t begin, std::size_t end, double* fBlock) {
  if (!ps_.moreContacts.empty()) {
    ps_.applyContactForces(begin, end, fBlock);
    return;
  }
  // One surface per particle: the branch-free loop (with the power, one tile's sum of
  // contactPower: added as contactPower adds its tiles).
  double power = 0.0;
  contactForces(ps_, begin, end, fBlock, ps_.pressed.data() + begin, ps_.sticking.data() + begin,
                capturing_ && fusable_ ? &power : nullptr);
  if (capturing_) captured_ += power;
}

}  // namespace partsim::fast
