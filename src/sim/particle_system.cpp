#include "sim/particle_system.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/multiversion.h"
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
// A contact's normal in double precision, scaled to unit length there: the float normal is
// unit only to ~1e-7, and with it I - n nᵀ is not quite a projector, so the filtered system
// S A S and the friction drag's c (I - n nᵀ) came out non-symmetric by ~1e-9 relative (large
// with static friction's large c): enough to stall CG at tight tolerances and, on
// scenes/cloth.toml at cg_tolerance 1e-9, to make it diverge. Used by every product and block
// of the implicit solve; the explicit contact force keeps the float normal.
inline void unitNormal(const float* f, double* n) {
  const double x = f[0], y = f[1], z = f[2];
  const double len = std::sqrt(x * x + y * y + z * z);
  const double inv = len > 0.0 ? 1.0 / len : 0.0;
  n[0] = x * inv, n[1] = y * inv, n[2] = z * inv;
}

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

void ParticleSystem::computeForces() { evaluateForces(false); }

void ParticleSystem::evaluateForces(bool frictionDrags) {
  parallel::fill(f.data(), f.size(), 0.0);  // 1. clear force accumulators
  for (auto& force : forces_) {             // 2. apply every force object
    Stopwatch sw;
    force->apply(*this);
    force->seconds += sw.seconds();
    ++force->calls;
  }
  // The friction drags only for an implicit step (forceEval), which is the only user of them:
  // an explicit evaluation does not clear or write them (applyContactForces writes them only
  // when they are sized).
  if (contactsEnabled && frictionDrags) {
    frictionDrag_.resize(count());
    parallel::fill(frictionDrag_.data(), frictionDrag_.size(), 0.0);
  } else {
    frictionDrag_.clear();
  }
  if (contactsEnabled) applyContactForces();  // only scenes with colliders pay for it
}

void ParticleSystem::addForce(std::unique_ptr<Force> force) {
  perParticle_.push_back(dynamic_cast<PerParticleForce*>(force.get()));
  fused_.push_back(perParticle_.back() ? perParticle_.back()->fused() : PerParticleForce::Fused{});
  forces_.push_back(std::move(force));
  fusable_ = fused_.size() <= 2 && std::all_of(fused_.begin(), fused_.end(), [](const auto& term) {
               return term.kind != PerParticleForce::Fused::Kind::None;
             });
}

namespace {

using Kind = PerParticleForce::Fused::Kind;

// One force's fused term on one force component: exactly what its applyRange does to it.
template <Kind K>
inline double fusedTerm(double f, double m, double v, const PerParticleForce::Fused& t, int c) {
  if constexpr (K == Kind::Weight) return f + m * t.g[c];  // Gravity: f += m g
  return f - t.k * v;                                      // ViscousDrag: f -= k v
}

// The fused loop for forces of kinds K0 (and K1 unless None): per component, the cleared
// accumulator and each force's term in order; then, if Gather, the gather · (1/m) into out
// (else out gets the forces).
template <Kind K0, Kind K1, bool Gather>
PARTSIM_MULTIVERSION void fusedLoop(const double* m, const double* w, const double* v,
                                    const PerParticleForce::Fused& t0,
                                    const PerParticleForce::Fused& t1, std::size_t n, double* out) {
  for (std::size_t i = 0; i < n; ++i) {
    const double mi = m[i], wi = w[i];
    for (int c = 0; c < 3; ++c) {
      double f = 0.0;
      f = fusedTerm<K0>(f, mi, v[3 * i + c], t0, c);
      if constexpr (K1 != Kind::None) f = fusedTerm<K1>(f, mi, v[3 * i + c], t1, c);
      out[3 * i + c] = Gather ? f * wi : f;
    }
  }
}

template <bool Gather>
void fusedDispatch(const std::vector<PerParticleForce::Fused>& terms, const double* m,
                   const double* w, const double* v, std::size_t n, double* out) {
  const auto& t0 = terms[0];
  const auto& t1 = terms.size() > 1 ? terms[1] : terms[0];
  const Kind k0 = t0.kind, k1 = terms.size() > 1 ? t1.kind : Kind::None;
  if (k0 == Kind::Weight && k1 == Kind::Drag)
    fusedLoop<Kind::Weight, Kind::Drag, Gather>(m, w, v, t0, t1, n, out);
  else if (k0 == Kind::Drag && k1 == Kind::Weight)
    fusedLoop<Kind::Drag, Kind::Weight, Gather>(m, w, v, t0, t1, n, out);
  else if (k0 == Kind::Weight && k1 == Kind::Weight)
    fusedLoop<Kind::Weight, Kind::Weight, Gather>(m, w, v, t0, t1, n, out);
  else if (k0 == Kind::Drag && k1 == Kind::Drag)
    fusedLoop<Kind::Drag, Kind::Drag, Gather>(m, w, v, t0, t1, n, out);
  else if (k0 == Kind::Weight)
    fusedLoop<Kind::Weight, Kind::None, Gather>(m, w, v, t0, t1, n, out);
  else
    fusedLoop<Kind::Drag, Kind::None, Gather>(m, w, v, t0, t1, n, out);
}

}  // namespace

bool ParticleSystem::fused(std::size_t begin, std::size_t end, bool gather, double* out,
                           double* seconds) {
  if (!fusable_) return false;
  const double start = seconds ? Stopwatch::now() : 0.0;
  const double* m = mass.data() + begin;
  const double* w = invMass.data() + begin;
  const double* vs = v.data() + 3 * begin;
  if (gather)
    fusedDispatch<true>(fused_, m, w, vs, end - begin, out);
  else
    fusedDispatch<false>(fused_, m, w, vs, end - begin, out);
  const std::size_t nf = forces_.size();
  if (seconds) {
    const double share = (Stopwatch::now() - start) / static_cast<double>(nf);
    for (std::size_t k = 0; k < nf; ++k) seconds[k] += share;
  }
  if (begin == 0)
    for (auto& force : forces_) ++force->calls;
  return true;
}

bool ParticleSystem::fusedAccel(std::size_t begin, std::size_t end, double* a, double* seconds) {
  if (!fusable_) return false;
  if (contactsEnabled && std::memchr(resting.data() + begin, 1, end - begin)) return false;
  return fused(begin, end, /*gather=*/true, a, seconds);
}

bool ParticleSystem::separable() const {
  return std::all_of(perParticle_.begin(), perParticle_.end(),
                     [](const PerParticleForce* p) { return p != nullptr; });
}

void ParticleSystem::computeForces(std::size_t begin, std::size_t end, double time, double* fBlock,
                                   double* seconds) {
  if (fused(begin, end, /*gather=*/false, fBlock, seconds)) {  // 1-2 in one loop
    if (contactsEnabled) applyContactForces(begin, end, fBlock);
    return;
  }
  std::fill(fBlock, fBlock + 3 * (end - begin), 0.0);
  for (std::size_t k = 0; k < forces_.size(); ++k) {
    if (seconds) {
      Stopwatch sw;
      perParticle_[k]->applyRange(*this, begin, end, time, fBlock);
      seconds[k] += sw.seconds();
    } else {
      perParticle_[k]->applyRange(*this, begin, end, time, fBlock);
    }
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
  evaluateForces(true);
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
    double nrm[3];
    unitNormal(contact[i].normal, nrm);
    const double* di = &d[3 * i];
    const double dn = di[0] * nrm[0] + di[1] * nrm[1] + di[2] * nrm[2];
    const double c = scale * frictionDrag_[i];
    for (int k = 0; k < 3; ++k) out[3 * i + k] += c * (di[k] - dn * nrm[k]);
  }
}

void Force::prepareImplicit(const ParticleSystem& ps, double, double* kv) {
  if (kv) addJacobianProducts(ps, ps.v.data(), nullptr, kv, JacobianForm::Symmetric);
}

bool ParticleSystem::prepareSystem(double h, double* stiffnessTimesVelocity) {
  for (auto& force : forces_)
    if (force->hasJacobians() && !force->linearizes()) return false;
  if (stiffnessTimesVelocity) parallel::fill(stiffnessTimesVelocity, x.size(), 0.0);
  for (auto& force : forces_) {  // in jacobianProducts' order, so the same sums
    if (!force->hasJacobians()) continue;
    Stopwatch sw;
    force->prepareImplicit(*this, h, stiffnessTimesVelocity);
    force->seconds += sw.seconds();
  }
  systemStep_ = h;
  return true;
}

void ParticleSystem::systemProduct(const double* p, double* out) {
  const std::size_t n = count();
  // The padded form (force.h) for systems whose vectors stay in cache: beyond, packing them
  // costs more memory traffic than the 4-wide loads save (measured, one product of a cloth's
  // springs: 64² 80 -> 57 µs, 128² 327 -> 231 µs; 256² 1403 -> 1470-1714 µs). All on this
  // thread: at these sizes another core's share came back slower than it went (the 96²
  // cloth's product, 114 µs on one thread, took 140 on two: the vectors' cache lines moved
  // between the cores at every product). out = M p + the padded forces' sum, then the rest.
  const bool padded = n <= 2 * parallel::kGrainSolverParticles &&
                      std::any_of(forces_.begin(), forces_.end(), [](const auto& force) {
                        return force->hasJacobians() && force->systemProductPadded();
                      });
  if (padded) {
    p4_.resize(4 * n);
    out4_.resize(4 * n);
    for (std::size_t i = 0; i < n; ++i) {
      for (int c = 0; c < 3; ++c) p4_[4 * i + c] = p[3 * i + c];
      p4_[4 * i + 3] = 0.0;
      for (int c = 0; c < 4; ++c) out4_[4 * i + c] = 0.0;
    }
    for (auto& force : forces_) {
      if (!force->hasJacobians() || !force->systemProductPadded()) continue;
      Stopwatch sw;
      force->addSystemProductPadded(p4_.data(), out4_.data());
      force->seconds += sw.seconds();
    }
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) out[3 * i + c] = mass[i] * p[3 * i + c] + out4_[4 * i + c];
  } else {
    parallel::forRange(n, parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i)
        for (int c = 0; c < 3; ++c) out[3 * i + c] = mass[i] * p[3 * i + c];
    });
  }
  for (auto& force : forces_) {
    if (!force->hasJacobians() || (padded && force->systemProductPadded())) continue;
    Stopwatch sw;
    force->addSystemProduct(p, out);
    force->seconds += sw.seconds();
  }
  addFrictionDrag(p, systemStep_, out);  // - h ∂f/∂v of the friction drag: h c P_t
}

namespace {

// A particle free only along a surface of unit normal n (filter): its block B becomes
// S B S + s n nᵀ, S = I - n nᵀ, s = nᵀ B n, whose inverse is (S B S)⁺ on the surface plus
// n nᵀ / s. After the filter the preconditioner applies (S B S)⁺, the exact inverse of the
// block of the filtered matrix S A S (Baraff & Witkin 1998, section 5.3).
void filterBlock(double* b, const double* nn) {
  const double w[3] = {b[0] * nn[0] + b[3] * nn[1] + b[4] * nn[2],
                       b[3] * nn[0] + b[1] * nn[1] + b[5] * nn[2],
                       b[4] * nn[0] + b[5] * nn[1] + b[2] * nn[2]};  // B n
  const double s = nn[0] * w[0] + nn[1] * w[1] + nn[2] * w[2];
  static constexpr int kRow[6] = {0, 1, 2, 0, 0, 1}, kCol[6] = {0, 1, 2, 1, 2, 2};
  for (int e = 0; e < 6; ++e) {
    const int r = kRow[e], c = kCol[e];
    b[e] += -nn[r] * w[c] - w[r] * nn[c] + 2.0 * s * nn[r] * nn[c];
  }
}

// The friction drag's h c P_t (applyContactForces) on the diagonal blocks of the particles
// in `list` (blocks: xx, yy, zz, xy, xz, yz).
void addFrictionBlocks(const std::vector<std::size_t>& list, const std::vector<double>& drag,
                       const std::vector<ParticleSystem::Contact>& contact, double h,
                       double* blocks) {
  for (std::size_t i : list) {
    double u[3];
    unitNormal(contact[i].normal, u);
    const double hc = h * drag[i];
    double* b = &blocks[6 * i];
    b[0] += hc * (1.0 - u[0] * u[0]), b[1] += hc * (1.0 - u[1] * u[1]);
    b[2] += hc * (1.0 - u[2] * u[2]);
    b[3] -= hc * u[0] * u[1], b[4] -= hc * u[0] * u[2], b[5] -= hc * u[1] * u[2];
  }
}

}  // namespace

bool ParticleSystem::systemDiagonal(double* blocks) {
  const std::size_t n = count();
  for (std::size_t i = 0; i < n; ++i) {
    double* b = &blocks[6 * i];
    b[0] = b[1] = b[2] = mass[i];
    b[3] = b[4] = b[5] = 0.0;
  }
  for (auto& force : forces_)
    if (force->hasJacobians()) force->addDiagonalBlocks(blocks);
  addFrictionBlocks(frictionList_, frictionDrag_, contact, systemStep_, blocks);
  if (contactsEnabled)
    for (std::size_t i = 0; i < n; ++i) {
      if (!(resting[i] && pressed[i]) || invMass[i] == 0.0) continue;
      double nn[3];
      unitNormal(contact[i].normal, nn);
      filterBlock(&blocks[6 * i], nn);
    }
  for (const Constraint& k : constraints_) filterBlock(&blocks[6 * k.i], k.n);
  return true;
}

bool ParticleSystem::systemGraph(std::vector<SystemEdge>& edges, double* node) {
  edges.clear();
  for (std::size_t i = 0; i < count(); ++i) {
    double* b = &node[6 * i];
    b[0] = b[1] = b[2] = mass[i];
    b[3] = b[4] = b[5] = 0.0;
  }
  for (auto& force : forces_) {
    if (!force->hasJacobians() || force->addSystemEdges(edges)) continue;
    if (!force->blockDiagonalSystem()) return false;
    force->addDiagonalBlocks(node);
  }
  addFrictionBlocks(frictionList_, frictionDrag_, contact, systemStep_, node);
  return true;
}

void ParticleSystem::filter(double* a) const {
  // Called on CG vectors, a few times per iteration (parallel.h, kGrainSolverParticles).
  parallel::forRange(count(), parallel::kGrainSolverParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      double* ai = &a[3 * i];
      if (invMass[i] == 0.0) {
        ai[0] = ai[1] = ai[2] = 0.0;
      } else if (contactsEnabled && resting[i] && pressed[i]) {
        double nrm[3];
        unitNormal(contact[i].normal, nrm);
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
