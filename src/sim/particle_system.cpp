#include "sim/particle_system.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "core/parallel.h"
#include "core/stopwatch.h"
#include "sim/collider.h"
#include "sim/contact_kernels.h"
#include "sim/unit_normal.h"

namespace partsim {

void ParticleSystem::reserve(std::size_t n) {
  x.reserve(3 * n);
  v.reserve(3 * n);
  f.reserve(3 * n);
  mass.reserve(n);
  invMass.reserve(n);
  radius.reserve(n);
  color.reserve(3 * n);
  id.reserve(n);
  age.reserve(n);
  lifetime.reserve(n);
  colorMap.reserve(n);
  resting.reserve(n);
  sticking.reserve(n);
  contact.reserve(n);
  if (severalContacts) moreContacts.reserve(n);
  pressed.reserve(n);
}

std::size_t ParticleSystem::add(const ParticleInit& p) {
  const std::size_t i = count();
  // push_back per component: a range insert of 3 values calls memmove (placing 1M particles
  // spent a quarter of its time there).
  for (int k = 0; k < 3; ++k) {
    x.push_back(p.x[k]);
    // A pinned particle never moves: it keeps no velocity either (only its zero inverse
    // mass would stop forces from moving it, not an initial velocity).
    v.push_back(p.pinned ? 0.0 : p.v[k]);
    f.push_back(0.0);
    color.push_back(p.color[k]);
  }
  mass.push_back(p.mass);
  invMass.push_back(p.pinned ? 0.0 : 1.0 / p.mass);
  radius.push_back(p.radius);
  id.push_back(nextId++);
  age.push_back(0.0);
  lifetime.push_back(p.lifetime);
  colorMap.push_back(p.colorMap);
  resting.push_back(0);
  sticking.push_back(0);
  contact.emplace_back();
  if (severalContacts) moreContacts.emplace_back();
  pressed.push_back(0);
  return i;
}

namespace {
// Keeps the elements whose particle is alive; `width` values per particle.
template <typename T>
void compact(std::vector<T>& a, const std::vector<std::uint8_t>& dead, std::size_t width) {
  std::size_t out = 0;
  const std::size_t n = dead.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (dead[i]) continue;
    if (out != i) std::copy_n(a.begin() + i * width, width, a.begin() + out * width);
    ++out;
  }
  a.resize(out * width);
}
}  // namespace

void ParticleSystem::removeIf(const std::vector<std::uint8_t>& dead) {
  compact(x, dead, 3);
  compact(v, dead, 3);
  compact(f, dead, 3);
  compact(mass, dead, 1);
  compact(invMass, dead, 1);
  compact(radius, dead, 1);
  compact(color, dead, 3);
  compact(id, dead, 1);
  compact(age, dead, 1);
  compact(lifetime, dead, 1);
  compact(colorMap, dead, 1);
  compact(resting, dead, 1);
  compact(sticking, dead, 1);
  compact(contact, dead, 1);
  if (moreContacts.size() == dead.size())
    compact(moreContacts, dead, 1);
  else
    moreContacts.clear();  // not in use (the World sizes it again before the next collision)
  compact(pressed, dead, 1);
}

void ParticleSystem::getState(double* out) const {
  const std::size_t n3 = x.size();
  parallel::copy(x.data(), n3, out);
  parallel::copy(v.data(), n3, out + n3);
}

void ParticleSystem::setState(const double* in, double time) {
  const std::size_t n3 = x.size();
  parallel::copy(in, n3, x.data());
  parallel::copy(in + n3, n3, v.data());
  t = time;
}

void ParticleSystem::addForce(std::unique_ptr<Force> force) {
  stepMatrix_.push_back(dynamic_cast<StepMatrixForce*>(force.get()));
  separable_ = separable_ && dynamic_cast<PerParticleForce*>(force.get()) != nullptr;
  forces_.push_back(std::move(force));
}

void ParticleSystem::applyForces() {
  for (auto& force : forces_) {
    Stopwatch sw;
    force->apply(*this);
    force->seconds += sw.seconds();
    ++force->calls;
  }
}

void ParticleSystem::computeForces() {
  parallel::fill(f.data(), f.size(), 0.0);  // 1. clear the force accumulators
  applyForces();                            // 2. every force object adds its part
  if (contactsEnabled) {                    // 3. contact forces (scenes with colliders only)
    double* fs = f.data();
    parallel::forRange(count(), parallel::kGrainParticles,
                       [&](std::size_t b, std::size_t e) { applyContactForces(b, e, fs + 3 * b); });
  }
  if (constraintSet_) constraintSet_->applyForces(*this);  // 4. constraint forces (lagrange)
}

void ParticleSystem::derivEval(double* out) {
  computeForces();
  // 5. gather [v, f/m]
  const std::size_t n3 = v.size();
  parallel::copy(v.data(), n3, out);
  gatherAccelerations(out + n3);
}

void ParticleSystem::accelEval(double* a) {
  computeForces();
  gatherAccelerations(a);
}

void ParticleSystem::gatherAccelerations(double* a) const {
  parallel::forRange(count(), parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i)
      for (int k = 0; k < 3; ++k) a[3 * i + k] = f[3 * i + k] * invMass[i];
  });
}

void ParticleSystem::applyContactForces(std::size_t begin, std::size_t end, double* fBlock,
                                        double* drag) {
  // Resting contact (Witkin & Baraff): a particle lying on a collider feels no inward
  // normal force — the contact force cancels it — so it neither sinks nor jitters. The
  // cancelled force N drives Coulomb friction (applyFriction).
  // Only resting particles, found with memchr (a handful among many thousands).
  const std::uint8_t* r = resting.data();
  for (std::size_t i = begin; i < end; ++i) {
    const void* next = std::memchr(r + i, 1, end - i);
    if (!next) break;
    i = static_cast<std::size_t>(static_cast<const std::uint8_t*>(next) - r);
    double* fi = &fBlock[3 * (i - begin)];
    if (!moreContacts.empty() && moreContacts[i].count > 0) {
      applyCornerContact(i, fi, drag);
      continue;
    }
    // One surface: cancel f_n, then Coulomb friction against N = -f_n (contact_kernels.h).
    const contact::OneSurface c =
        contact::oneSurfaceContact(contact[i].normal, contact[i].friction, &v[3 * i],
                                   stickSpeed * stickSpeed, fi, pressed[i], sticking[i]);
    if (drag && c.friction) setFrictionDrag(i, c.limit, c.result, drag);
  }
}

void ParticleSystem::applyCornerContact(std::size_t i, double* fi, double* drag) {
  // Several surfaces at once (a floor and a wall): each cancels the part of f pushing into
  // it, in turn. For surfaces at right angles (a box) one sweep is exact; at other angles
  // (a wedge) a cancellation can push into a surface already passed, so the sweeps repeat
  // (they converge geometrically; what little is left, the collision pass corrects).
  const MoreContacts& more = moreContacts[i];
  const int surfaces = 1 + more.count;
  const auto normalOf = [&](int s) { return s == 0 ? contact[i].normal : more.normal[s - 1]; };
  double normalForce[kMaxSurfaces] = {};
  std::uint8_t mask = 0;
  for (int sweep = 0; sweep < 4; ++sweep) {
    bool cancelled = false;
    for (int s = 0; s < surfaces; ++s) {
      const float* nrm = normalOf(s);
      const double fn = fi[0] * nrm[0] + fi[1] * nrm[1] + fi[2] * nrm[2];
      if (!(fn < 0.0)) continue;
      for (int k = 0; k < 3; ++k) fi[k] -= fn * nrm[k];
      normalForce[s] -= fn;
      mask = static_cast<std::uint8_t>(mask | (1u << s));
      cancelled = true;
    }
    if (!cancelled) break;
  }
  pressed[i] = mask;
  if (mask == 0) {  // pulled off every surface
    sticking[i] = 0;
    return;
  }
  // Coulomb friction against the sum of the normal forces, each with its surface's
  // coefficient, in the directions all the pressed surfaces leave free.
  double limit = contact[i].friction * normalForce[0];
  for (int s = 1; s < surfaces; ++s) limit += more.friction[s - 1] * normalForce[s];
  if (!(limit > 0.0)) return;
  double q[kMaxSurfaces][3];
  const int m = contactBasis(contact[i], &more, mask, q);
  double vt[3] = {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
  projectOut(q, m, vt);
  applyFriction(i, fi, limit, vt, drag);
}

inline void ParticleSystem::applyFriction(std::size_t i, double* fi, double limit, const double* vt,
                                          double* drag) {
  // Coulomb friction against the normal force N: static while |f_t| <= mu N and the particle
  // is (nearly) still, kinetic (mu N against the sliding direction) otherwise. limit = mu N.
  const contact::Friction r = contact::coulombFriction(fi, limit, vt, stickSpeed * stickSpeed);
  sticking[i] = r.sticks;
  if (drag) setFrictionDrag(i, limit, r, drag);
}

void ParticleSystem::setFrictionDrag(std::size_t i, double limit, const contact::Friction& r,
                                     double* drag) const {
  if (r.sticks) {
    // Static friction holds against the forces of the start of the step; an implicit step
    // also moves the springs, and a cancelled f_t that they relax during the step would push
    // the particle instead (up to mu·N: with N hundreds of times the weight, tens of m/s,
    // see below). So it also resists the tangential velocity the step produces, as a
    // drag that reaches mu·N at the sticking speed (c = mu·N / stickSpeed): a particle
    // that sticks leaves the step below about stickSpeed, and respond() stops it there.
    drag[i] = limit / stickSpeed;
    return;
  }
  // Kinetic friction, mu·N against the sliding. Applied explicitly over a step h it is
  // an impulse mu·N·h, which can exceed the momentum of the sliding: it would not stop
  // the particle but send it back. Implicit steps therefore see it as what it is at
  // this velocity, a drag -c v_t with c = mu·N/|v_t| (jacobianProducts, systemProduct):
  // backward Euler evaluates it at the end of the step, mu·N·|v_t'|/|v_t| against v_t',
  // which can slow a slide to rest and never reverses it — for the particle together
  // with the cloth its springs tie it to, which an explicit cap at m|v_t|/h would not
  // know about (docs/notes-sim.md#friction-as-a-drag). (The drag's coefficient is at most that of
  // static friction, mu·N / stickSpeed: a particle barely moving, pushed on by more than mu·N, must
  // not make the step's matrix arbitrarily stiff.) Not moving: no drag.
  const double len = r.slide;
  if (len > 0.0) drag[i] = limit / std::max(len, stickSpeed > 0.0 ? stickSpeed : len);
}

void ParticleSystem::forceEval(double* out) {
  // computeForces(), with the friction drags of the sliding and sticking particles recorded
  // for the implicit solve (the only user of them).
  startForceEval();
  applyForces();
  finishForceEval(out);
}

void ParticleSystem::startForceEval() {
  // The scene parser refuses lagrange constraints under implicit-euler; a World built by hand
  // must not run them silently without their forces either.
  if (constraintSet_ && constraintSet_->method() == ConstraintMethod::Lagrange)
    throw InputError(
        "implicit-euler cannot keep lagrange constraints (they are solved in "
        "derivEval); use method projection or an explicit integrator");
  parallel::fill(f.data(), f.size(), 0.0);
}

void ParticleSystem::finishForceEval(double* out) {
  if (contactsEnabled) {
    frictionDrag_.resize(count());
    parallel::fill(frictionDrag_.data(), frictionDrag_.size(), 0.0);
    double* fs = f.data();
    double* drag = frictionDrag_.data();
    parallel::forRange(count(), parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
      applyContactForces(b, e, fs + 3 * b, drag);
    });
  } else {
    frictionDrag_.clear();
  }
  parallel::copy(f.data(), f.size(), out);
  frictionList_.clear();  // the sliding particles whose friction the step treats as a drag
  for (std::size_t i = 0; i < frictionDrag_.size(); ++i)
    if (frictionDrag_[i] > 0.0) frictionList_.push_back(i);
}

void ParticleSystem::jacobianProducts(const double* dx, const double* dv, double* out) {
  parallel::fill(out, x.size(), 0.0);
  for (auto& force : forces_) {
    if (!force->hasJacobians()) continue;  // treated explicitly: only its f enters
    Stopwatch sw;
    force->addJacobianProducts(*this, dx, dv, out, Force::JacobianForm::Symmetric);
    force->seconds += sw.seconds();
  }
  if (dv != nullptr) addFrictionDrag(dv, -1.0, out);  // kinetic friction: ∂f/∂v = -c P_t
}

void ParticleSystem::addFrictionDrag(const double* d, double scale, double* out) const {
  for (std::size_t i : frictionList_) {
    double q[kMaxSurfaces][3];
    const int m = contactBasis(contact[i], moreContactsOf(i), pressed[i], q);
    double dt[3] = {d[3 * i], d[3 * i + 1], d[3 * i + 2]};
    projectOut(q, m, dt);  // P_t d, the tangential part
    const double c = scale * frictionDrag_[i];
    for (int k = 0; k < 3; ++k) out[3 * i + k] += c * dt[k];
  }
}

void ParticleSystem::filter(double* a) const {
  // Called on CG vectors, a few times per iteration (parallel.h, kGrainSolverParticles).
  parallel::forRange(count(), parallel::kGrainSolverParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      double* ai = &a[3 * i];
      if (invMass[i] == 0.0) {
        ai[0] = ai[1] = ai[2] = 0.0;
      } else if (contactsEnabled && resting[i] && pressed[i]) {
        double q[kMaxSurfaces][3];
        projectOut(q, contactBasis(contact[i], moreContactsOf(i), pressed[i], q), ai);
      }
    }
  });
  for (const Constraint& k : constraints_) {  // few, and each particle at most once
    double* ai = &a[3 * k.i];
    const double an = ai[0] * k.n[0] + ai[1] * k.n[1] + ai[2] * k.n[2];
    for (int c = 0; c < 3; ++c) ai[c] -= an * k.n[c];
  }
}

std::size_t ParticleSystem::constrainCrossings(const double* x1, double h, double* dv) {
  // Only planes constrain (Collider::planar): without one, no pass over the particles.
  if (colliders_ == nullptr || !(h > 0.0) ||
      std::none_of(colliders_->begin(), colliders_->end(),
                   [](const auto& c) { return c->planar(); }))
    return 0;
  const std::size_t n = count();
  if (constrained_.size() != n) constrained_.assign(n, 0);
  std::size_t added = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (invMass[i] == 0.0 || constrained_[i]) continue;
    if (contactsEnabled && resting[i] && pressed[i]) continue;  // its normal is held already
    const double* p = &x1[3 * i];
    for (const auto& c : *colliders_) {
      if (!c->planar()) continue;
      const double d = c->distance(p);
      if (!(d < 0.0)) continue;
      Constraint k{i, {0.0, 0.0, 0.0}};
      c->normalAt(p, k.n);
      // End on the plane: n·x1' = n·x1 - d, i.e. normal velocity (n·(x1 - x0) - d) / h.
      double moved = 0.0, vn = 0.0, dvn = 0.0;
      for (int a = 0; a < 3; ++a) {
        moved += k.n[a] * (p[a] - x[3 * i + a]);
        vn += k.n[a] * v[3 * i + a];
        dvn += k.n[a] * dv[3 * i + a];
      }
      const double change = (moved - d) / h - vn;  // the prescribed Δv along n
      for (int a = 0; a < 3; ++a) dv[3 * i + a] += (change - dvn) * k.n[a];
      constraints_.push_back(k);
      constrained_[i] = 1;
      ++added;
      break;
    }
  }
  return added;
}

void ParticleSystem::clearConstraints() {
  for (const Constraint& k : constraints_) constrained_[k.i] = 0;
  constraints_.clear();
}

bool ParticleSystem::conservative() const {
  return !contactsEnabled && std::all_of(forces_.begin(), forces_.end(),
                                         [](const auto& force) { return force->conservative(); });
}

double ParticleSystem::nonConservativePower() {
  double power = 0.0;
  for (const auto& force : forces_) power += force->nonConservativePower(*this);
  return contactsEnabled ? power + contactPower() : power;
}

double ParticleSystem::contactPower() {
  // The contact force depends on all the others (it cancels their inward normal part):
  // f_contact = (computeForces with contacts) - (without). The flags an evaluation sets
  // (pressed, sticking) and the accumulators are put back.
  const std::vector<double> savedF = f;
  const std::vector<std::uint8_t> savedPressed = pressed, savedSticking = sticking;
  std::fill(f.begin(), f.end(), 0.0);
  for (auto& force : forces_) force->apply(*this);  // untimed: not a step's evaluation
  const std::vector<double> withoutContacts = f;
  applyContactForces(0, count(), f.data());
  double power = 0.0;
  for (std::size_t i = 0; i < count(); ++i) {
    if (invMass[i] == 0.0) continue;
    for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) power += (f[k] - withoutContacts[k]) * v[k];
  }
  f = savedF;
  pressed = savedPressed;
  sticking = savedSticking;
  return power;
}

double ParticleSystem::kineticEnergy() const {
  // Fixed chunks summed in order (parallel.h): the same bits for every thread count.
  return parallel::sum(count(), parallel::kChunk, [&](std::size_t b, std::size_t end) {
    double e = 0.0;
    for (std::size_t i = b; i < end; ++i) {
      if (invMass[i] == 0.0) continue;  // pinned particles do not move
      const double* vi = &v[3 * i];
      e += 0.5 * mass[i] * (vi[0] * vi[0] + vi[1] * vi[1] + vi[2] * vi[2]);
    }
    return e;
  });
}

double ParticleSystem::potentialEnergy() const {
  double e = 0.0;
  for (const auto& force : forces_)
    if (force->hasPotential()) e += force->potentialEnergy(*this);
  return e;
}

}  // namespace partsim
