#include "sim/particle_system.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/parallel.h"
#include "core/stopwatch.h"
#include "sim/collider.h"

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
  pressed.reserve(n);
}

std::size_t ParticleSystem::add(const ParticleInit& p) {
  const std::size_t i = count();
  x.insert(x.end(), p.x, p.x + 3);
  // A pinned particle never moves: it keeps no velocity either (only its zero inverse mass
  // would stop forces from moving it, not an initial velocity).
  if (p.pinned)
    v.insert(v.end(), 3, 0.0);
  else
    v.insert(v.end(), p.v, p.v + 3);
  f.insert(f.end(), 3, 0.0);
  mass.push_back(p.mass);
  invMass.push_back(p.pinned ? 0.0 : 1.0 / p.mass);
  radius.push_back(p.radius);
  color.insert(color.end(), p.color, p.color + 3);
  id.push_back(nextId_++);
  age.push_back(0.0);
  lifetime.push_back(p.lifetime);
  colorMap.push_back(p.colorMap);
  resting.push_back(0);
  sticking.push_back(0);
  contact.emplace_back();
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

void ParticleSystem::computeForces() {
  parallel::fill(f.data(), f.size(), 0.0);  // 1. clear force accumulators
  for (auto& force : forces_) {             // 2. apply every force object
    Stopwatch sw;
    force->apply(*this);
    force->seconds += sw.seconds();
    ++force->calls;
  }
  if (contactsEnabled) {  // only scenes with colliders pay for it
    frictionDrag_.resize(count());
    parallel::fill(frictionDrag_.data(), frictionDrag_.size(), 0.0);
    applyContactForces();
  } else {
    frictionDrag_.clear();
  }
}

void ParticleSystem::addForce(std::unique_ptr<Force> force) {
  perParticle_.push_back(dynamic_cast<PerParticleForce*>(force.get()));
  forces_.push_back(std::move(force));
}

bool ParticleSystem::separable() const {
  return std::all_of(perParticle_.begin(), perParticle_.end(),
                     [](const PerParticleForce* p) { return p != nullptr; });
}

void ParticleSystem::computeForces(std::size_t begin, std::size_t end, double time, double* fBlock,
                                   double* seconds) {
  std::fill(fBlock, fBlock + 3 * (end - begin), 0.0);
  for (std::size_t k = 0; k < forces_.size(); ++k) {
    Stopwatch sw;
    perParticle_[k]->applyRange(*this, begin, end, time, fBlock);
    seconds[k] += sw.seconds();
    if (begin == 0) ++forces_[k]->calls;
  }
  if (contactsEnabled) applyContactForces(begin, end, fBlock);
}

void ParticleSystem::applyContactForces() {
  double* fs = f.data();
  parallel::forRange(count(), parallel::kGrainParticles,
                     [&](std::size_t b, std::size_t e) { applyContactForces(b, e, fs + 3 * b); });
}

void ParticleSystem::applyContactForces(std::size_t begin, std::size_t end, double* fBlock) {
  // Resting contact (Witkin & Baraff): a particle lying on a collider feels no inward
  // normal force — the contact force cancels it — so it neither sinks nor jitters. The
  // cancelled force N drives Coulomb friction: static while |f_T| <= mu N and the particle
  // is (nearly) still, kinetic (mu N against the sliding direction) otherwise.
  // Only resting particles, found with memchr (a handful among many thousands).
  const std::uint8_t* r = resting.data();
  for (std::size_t i = begin; i < end; ++i) {
    const void* next = std::memchr(r + i, 1, end - i);
    if (!next) break;
    i = static_cast<std::size_t>(static_cast<const std::uint8_t*>(next) - r);
    const float* nrm = contact[i].normal;
    double* fi = &fBlock[3 * (i - begin)];
    const double fn = fi[0] * nrm[0] + fi[1] * nrm[1] + fi[2] * nrm[2];
    pressed[i] = fn < 0.0;
    if (fn >= 0.0) {  // pulled off the surface: no contact force
      sticking[i] = 0;
      continue;
    }
    for (int k = 0; k < 3; ++k) fi[k] -= fn * nrm[k];
    const double normalForce = -fn, mu = contact[i].friction;
    if (mu <= 0.0) continue;
    const double* vi = &v[3 * i];
    const double vn = vi[0] * nrm[0] + vi[1] * nrm[1] + vi[2] * nrm[2];
    double vt[3], vtLen2 = 0.0, ftLen2 = 0.0;
    for (int k = 0; k < 3; ++k) {
      vt[k] = vi[k] - vn * nrm[k];
      vtLen2 += vt[k] * vt[k];
      ftLen2 += fi[k] * fi[k];
    }
    const double limit = mu * normalForce;
    if (vtLen2 < stickSpeed * stickSpeed && ftLen2 <= limit * limit) {
      for (int k = 0; k < 3; ++k) fi[k] = 0.0;  // static friction holds
      // It holds against the forces of the start of the step; an implicit step also
      // moves the springs, and a cancelled f_t that they relax during the step would push
      // the particle instead (up to mu·N: with N hundreds of times the weight, tens of m/s,
      // see below). So it also resists the tangential velocity the step produces, as a
      // drag that reaches mu·N at the sticking speed (c = mu·N / stickSpeed): a particle
      // that sticks leaves the step below about stickSpeed, and respond() stops it there.
      if (frictionDrag_.size() == count()) frictionDrag_[i] = limit / stickSpeed;
      sticking[i] = 1;
      continue;
    }
    sticking[i] = 0;
    // Kinetic friction, mu·N against the sliding. Applied explicitly over a step h it is
    // an impulse mu·N·h, which can exceed the momentum of the sliding: it would not stop
    // the particle but send it back. Implicit steps therefore see it as what it is at
    // this velocity, a drag -c v_t with c = mu·N/|v_t| (jacobianProducts, systemProduct):
    // backward Euler evaluates it at the end of the step, mu·N·|v_t'|/|v_t| against v_t',
    // which can slow a slide to rest and never reverses it — for the particle together
    // with the cloth its springs tie it to, which an explicit cap at m|v_t|/h would not
    // know about. Measured on scenes/cloth.toml with CG iterates other than those of
    // cg_tolerance 1e-4 (and no plane constraints): a cloth corner landing on the ground
    // (mu 0.5), pressed with N ≈ 0.4–1.7 N (up to 700 times its weight: springs squeezed
    // against the ground), sliding at 0.3–0.5 m/s, got h·mu·N/m ≈ 15–58 m/s of explicit
    // "friction" and was thrown back at 8–20 m/s, the energy rising from 3 to 7–33 J.
    // (The drag's coefficient is at most that of static friction, mu·N / stickSpeed: a
    // particle barely moving, pushed on by more than mu·N, must not make the step's matrix
    // arbitrarily stiff.)
    if (vtLen2 > 0.0) {
      const double len = std::sqrt(vtLen2);
      for (int k = 0; k < 3; ++k) fi[k] -= limit / len * vt[k];
      if (frictionDrag_.size() == count())
        frictionDrag_[i] = limit / std::max(len, stickSpeed > 0.0 ? stickSpeed : len);
      continue;
    }
    // Not moving, tangential force above mu·N: mu·N against that force (less than it).
    const double len = std::sqrt(ftLen2);
    if (len > 0.0) {
      const double s = limit / len;
      for (int k = 0; k < 3; ++k) fi[k] -= s * fi[k];
    }
  }
}

void ParticleSystem::derivEval(double* out) {
  // 3. gather [v, f/m]
  const std::size_t n3 = v.size();
  parallel::copy(v.data(), n3, out);
  accelEval(out + n3);
}

void ParticleSystem::accelEval(double* a) {
  computeForces();
  parallel::forRange(count(), parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const double w = invMass[i];
      a[3 * i + 0] = f[3 * i + 0] * w;
      a[3 * i + 1] = f[3 * i + 1] * w;
      a[3 * i + 2] = f[3 * i + 2] * w;
    }
  });
}

void ParticleSystem::forceEval(double* out) {
  computeForces();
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
  if (dv == nullptr) return;
  for (std::size_t i : frictionList_) {  // kinetic friction as a drag: ∂f/∂v = -c P_t
    const float* nrm = contact[i].normal;
    const double* d = &dv[3 * i];
    const double dn = d[0] * nrm[0] + d[1] * nrm[1] + d[2] * nrm[2];
    for (int k = 0; k < 3; ++k) out[3 * i + k] -= frictionDrag_[i] * (d[k] - dn * nrm[k]);
  }
}

bool ParticleSystem::prepareSystem(double h) {
  for (auto& force : forces_)
    if (force->hasJacobians() && !force->linearizes()) return false;
  for (auto& force : forces_) {
    if (!force->hasJacobians()) continue;
    Stopwatch sw;
    force->prepareImplicit(*this, h);
    force->seconds += sw.seconds();
  }
  systemStep_ = h;
  return true;
}

void ParticleSystem::systemProduct(const double* p, double* out) {
  parallel::forRange(count(), parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i)
      for (int c = 0; c < 3; ++c) out[3 * i + c] = mass[i] * p[3 * i + c];
  });
  for (auto& force : forces_) {
    if (!force->hasJacobians()) continue;
    Stopwatch sw;
    force->addSystemProduct(p, out);
    force->seconds += sw.seconds();
  }
  for (std::size_t i : frictionList_) {  // - h ∂f/∂v of the friction drag: h c P_t
    const float* nrm = contact[i].normal;
    const double* d = &p[3 * i];
    const double dn = d[0] * nrm[0] + d[1] * nrm[1] + d[2] * nrm[2];
    const double hc = systemStep_ * frictionDrag_[i];
    for (int k = 0; k < 3; ++k) out[3 * i + k] += hc * (d[k] - dn * nrm[k]);
  }
}

bool ParticleSystem::systemDiagonal(double* blocks) {
  const std::size_t n = count();
  if (!constraints_.empty()) return false;
  if (contactsEnabled)
    for (std::size_t i = 0; i < n; ++i)
      if (resting[i] && pressed[i]) return false;
  for (std::size_t i = 0; i < n; ++i) {
    double* b = &blocks[6 * i];
    b[0] = b[1] = b[2] = mass[i];
    b[3] = b[4] = b[5] = 0.0;
  }
  for (auto& force : forces_)
    if (force->hasJacobians()) force->addDiagonalBlocks(blocks);
  for (std::size_t i : frictionList_) {  // the friction drag's h c P_t
    const float* u = contact[i].normal;
    const double hc = systemStep_ * frictionDrag_[i];
    double* b = &blocks[6 * i];
    b[0] += hc * (1.0 - u[0] * u[0]), b[1] += hc * (1.0 - u[1] * u[1]);
    b[2] += hc * (1.0 - u[2] * u[2]);
    b[3] -= hc * u[0] * u[1], b[4] -= hc * u[0] * u[2], b[5] -= hc * u[1] * u[2];
  }
  return true;
}

void ParticleSystem::filter(double* a) const {
  parallel::forRange(count(), parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      double* ai = &a[3 * i];
      if (invMass[i] == 0.0) {
        ai[0] = ai[1] = ai[2] = 0.0;
      } else if (contactsEnabled && resting[i] && pressed[i]) {
        const float* nrm = contact[i].normal;
        const double an = ai[0] * nrm[0] + ai[1] * nrm[1] + ai[2] * nrm[2];
        for (int k = 0; k < 3; ++k) ai[k] -= an * nrm[k];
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
  if (colliders_ == nullptr || colliders_->empty() || !(h > 0.0)) return 0;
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
