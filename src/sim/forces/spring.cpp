#include "sim/forces/spring.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>

#include "core/parallel.h"
#include "sim/fast/spring_padded_product.h"
#include "sim/fast/spring_step_terms.h"
#include "sim/particle_system.h"

namespace partsim {

namespace {

constexpr std::size_t kGrainSprings = 2048;
// The cached system product (prepareImplicit) is ~10 flops a spring, once per CG iteration. From
// this many springs in one force on, it runs over kProductBlocks blocks of particles, in parallel
// in the 3-wide form (addSystemProduct, which ParticleSystem uses for systems too large for the
// padded one). Below, one block. (Measurements: docs/notes-sim.md#blocked-spring-product.)
constexpr std::size_t kBlockedProductSprings = 16384;
constexpr std::size_t kProductBlocks = 8;

using Vec3 = Eigen::Vector3d;

// Particle i's 3-vector in an array of 3n doubles (x, v, f, a product), without a copy.
inline Eigen::Map<const Vec3> at(const double* a, std::size_t i) {
  return Eigen::Map<const Vec3>(a + 3 * i);
}
inline Eigen::Map<Vec3> at(double* a, std::size_t i) { return Eigen::Map<Vec3>(a + 3 * i); }

// f_a of spring s (f_b = -f_a); false when it exerts no force (|l| < 1e-12).
inline bool springForce(const SpringDef& s, const double* x, const double* v, double* fa) {
  const Vec3 l = at(x, s.a) - at(x, s.b);
  const Vec3 ldot = at(v, s.a) - at(v, s.b);
  const double len = l.norm();
  // As |l| -> 0 the direction l/|l| is undefined; the spring then exerts no force
  // (by symmetry there is no preferred direction), instead of dividing by zero.
  if (len < 1e-12) return false;
  const double mag = s.ks * (len - s.rest) + s.kd * ldot.dot(l) / len;
  at(fa, 0) = -mag * l / len;
  return true;
}

// The symmetric part of K dl + D dl̇ for a spring of direction u: df = -ks (u uᵀ dl +
// transverse P dl) - kd (u·dl̇) u, P = I - u uᵀ. Returns u·dl.
inline double springSymmetricTerm(const SpringDef& s, const Vec3& u, const Vec3& dl, double udldot,
                                  double transverse, double* df) {
  const double udl = u.dot(dl);
  const Vec3 pdl = dl - udl * u;  // P dl
  at(df, 0) = -s.ks * (udl * u + transverse * pdl) - s.kd * udldot * u;
  return udl;
}

// K dl + D dl̇ of spring s, the change of f_a (f_b changes by -df); false when zero.
inline bool springJacobianProduct(const SpringDef& s, const double* x, const double* v,
                                  const double* dx, const double* dv, bool exact, double* df) {
  const Vec3 l = at(x, s.a) - at(x, s.b);
  const Vec3 ldot = at(v, s.a) - at(v, s.b);
  const Vec3 dl = dx ? Vec3(at(dx, s.a) - at(dx, s.b)) : Vec3::Zero();
  const Vec3 dldot = dv ? Vec3(at(dv, s.a) - at(dv, s.b)) : Vec3::Zero();
  const double len = l.norm();
  if (len < 1e-12) return false;  // no force there (apply), so no Jacobian
  const Vec3 u = l / len;
  const double stretch = 1.0 - s.rest / len;  // transverse stiffness factor
  const double transverse = exact ? stretch : std::max(0.0, stretch);
  const double udl = springSymmetricTerm(s, u, dl, u.dot(dldot), transverse, df);
  if (exact && s.kd != 0.0) {
    // Position derivative of the damping force: -kd [u (P l̇)·dl + (l̇·u) P dl] / |l|.
    const double uldot = u.dot(ldot);
    // 0.0 + …: the signed zero of a sum started at 0 (the form the Jacobian tests check).
    const double pldotDl = 0.0 + (ldot - uldot * u).dot(dl);
    at(df, 0) -= s.kd * (u * pldotDl + uldot * (dl - udl * u)) / len;
  }
  return true;
}

// The block C = α u uᵀ + β I of a linearised spring (its part of A: sim/forces/spring.h), packed
// (xx yy zz xy xz yz), entry (i, j) computed as (α u_i) u_j (+ β on the diagonal).
inline void packedSpringBlock(const fast::SpringLinearisation& L, double* c) {
  const double* u = L.u;
  const double au[3] = {L.alpha * u[0], L.alpha * u[1], L.alpha * u[2]};
  c[0] = au[0] * u[0] + L.beta, c[1] = au[1] * u[1] + L.beta, c[2] = au[2] * u[2] + L.beta;
  c[3] = au[0] * u[1], c[4] = au[0] * u[2], c[5] = au[1] * u[2];
}

}  // namespace

std::string DampedSprings::name() const { return label_ + " x" + std::to_string(springs_.size()); }

void DampedSprings::apply(ParticleSystem& ps) {
  double* f = ps.f.data();
  const double* x = ps.x.data();
  const double* v = ps.v.data();
  if (parallel::parts(springs_.size(), kGrainSprings) > 1) {
    if (incEntry_.size() != 2 * springs_.size()) buildIncidence();
    parallel::forRange(springs_.size(), kGrainSprings, [&](std::size_t b, std::size_t e) {
      for (std::size_t j = b; j < e; ++j)
        acts_[j] = springForce(springs_[j], x, v, &perSpring_[3 * j]);
    });
    gather(perSpring_.data(), 3, f);
    return;
  }
  for (const SpringDef& s : springs_) {
    double fa[3];
    if (!springForce(s, x, v, fa)) continue;
    at(f, s.a) += at(fa, 0);
    at(f, s.b) -= at(fa, 0);
  }
}

bool DampedSprings::conservative() const {
  return std::all_of(springs_.begin(), springs_.end(),
                     [](const SpringDef& s) { return s.kd == 0; });
}

double DampedSprings::nonConservativePower(const ParticleSystem& ps) const {
  double power = 0.0;
  for (const SpringDef& s : springs_) {
    const Vec3 l = at(ps.x.data(), s.a) - at(ps.x.data(), s.b);
    const double len = l.norm();
    if (len < 1e-12) continue;  // no force there (apply)
    const double rate = (at(ps.v.data(), s.a) - at(ps.v.data(), s.b)).dot(l) / len;  // l̇·u
    power -= s.kd * rate * rate;
  }
  return power;
}

void DampedSprings::buildIncidence() const {
  std::size_t touched = 0;
  for (const SpringDef& s : springs_) touched = std::max({touched, s.a + 1, s.b + 1});
  incStart_.assign(touched + 1, 0);
  for (const SpringDef& s : springs_) ++incStart_[s.a + 1], ++incStart_[s.b + 1];
  for (std::size_t i = 0; i < touched; ++i) incStart_[i + 1] += incStart_[i];
  incEntry_.resize(2 * springs_.size());
  std::vector<std::uint32_t> next(incStart_.begin(), incStart_.end() - 1);
  for (std::size_t j = 0; j < springs_.size(); ++j) {  // spring order; a before b
    const auto e = static_cast<std::uint32_t>(2 * j);
    incEntry_[next[springs_[j].a]++] = e;
    incEntry_[next[springs_[j].b]++] = e + 1;
  }
  perSpring_.resize(3 * springs_.size());
  acts_.resize(springs_.size());
}

void DampedSprings::gather(const double* terms, std::size_t stride, double* out) const {
  const std::size_t touched = incStart_.size() - 1;
  parallel::forRange(touched, kGrainSprings / 2, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      auto o = at(out, i);
      for (std::uint32_t k = incStart_[i]; k < incStart_[i + 1]; ++k) {
        const std::uint32_t entry = incEntry_[k], j = entry >> 1;
        if (!acts_[j]) continue;
        const Eigen::Map<const Vec3> t(terms + stride * j);
        if (entry & 1u)
          o -= t;
        else
          o += t;
      }
    }
  });
}

std::string DampedSprings::involvement(const ParticleSystem& ps, std::size_t i, double h) const {
  double ks = -1.0;
  std::size_t n = 0;
  for (const SpringDef& s : springs_)
    if (s.a == i || s.b == i) ks = std::max(ks, s.ks), ++n;
  if (n == 0) return {};
  const double ratio = ps.invMass[i] * ks * h * h;
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "%s (%zu on it, stiffest ks = %g N/m: ks·h²/m = %.3g, explicit methods need ≪ 1)",
                name().c_str(), n, ks, ratio);
  return buf;
}

double DampedSprings::potentialEnergy(const ParticleSystem& ps) const {
  return parallel::sum(springs_.size(), parallel::kChunk, [&](std::size_t b, std::size_t end) {
    double e = 0.0;
    for (std::size_t j = b; j < end; ++j) {
      const SpringDef& s = springs_[j];
      const double stretch = (at(ps.x.data(), s.a) - at(ps.x.data(), s.b)).norm() - s.rest;
      e += 0.5 * s.ks * stretch * stretch;
    }
    return e;
  });
}

void DampedSprings::addJacobianProducts(const ParticleSystem& ps, const double* dx,
                                        const double* dv, double* out, JacobianForm form) const {
  const double* x = ps.x.data();
  const double* v = ps.v.data();
  const bool exact = form == JacobianForm::Exact;
  if (parallel::parts(springs_.size(), kGrainSprings) > 1) {
    if (incEntry_.size() != 2 * springs_.size()) buildIncidence();
    parallel::forRange(springs_.size(), kGrainSprings, [&](std::size_t b, std::size_t e) {
      for (std::size_t j = b; j < e; ++j)
        acts_[j] = springJacobianProduct(springs_[j], x, v, dx, dv, exact, &perSpring_[3 * j]);
    });
    gather(perSpring_.data(), 3, out);
    return;
  }
  for (const SpringDef& s : springs_) {
    double df[3];
    if (!springJacobianProduct(s, x, v, dx, dv, exact, df)) continue;
    at(out, s.a) += at(df, 0);
    at(out, s.b) -= at(df, 0);
  }
}

void DampedSprings::prepareImplicit(const ParticleSystem& ps, double h, double* kv) {
  // The symmetric form of addJacobianProducts, once per step: -(h² K + h D) = α u uᵀ + β I.
  // Each spring independently (parallel.h). With kv, in the same pass, kv += K v with
  // springJacobianProduct's operations (dx = v, dv = null, symmetric), summed as
  // addJacobianProducts sums them: in spring order on one part, else per spring and gathered.
  const double* x = ps.x.data();
  const double* v = ps.v.data();
  if (slot_.size() != springs_.size()) buildProductOrder();
  lin_.resize(springs_.size());
  const bool split = kv && parallel::parts(springs_.size(), kGrainSprings) > 1;
  if (split && incEntry_.size() != 2 * springs_.size()) buildIncidence();
  parallel::forRange(springs_.size(), kGrainSprings, [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) {
      const SpringDef& s = springs_[k];
      Linearised& L = lin_[slot_[k]];
      const Vec3 l = at(x, s.a) - at(x, s.b);
      const double len = l.norm();
      if (len < 1e-12) {  // no force there (apply), so no Jacobian
        L = Linearised{
            {0, 0, 0}, 0.0, 0.0, static_cast<std::uint32_t>(s.a), static_cast<std::uint32_t>(s.b)};
        if (split) acts_[k] = 0;
        continue;
      }
      L.a = static_cast<std::uint32_t>(s.a), L.b = static_cast<std::uint32_t>(s.b);
      Eigen::Map<Vec3> u(L.u);
      u = l / len;
      const double transverse = std::max(0.0, 1.0 - s.rest / len);
      L.alpha = h * h * s.ks * (1.0 - transverse) + h * s.kd;
      L.beta = h * h * s.ks * transverse;
      if (!kv) continue;
      double dfLocal[3];
      // u·dl̇ with dl̇ = 0, computed as springJacobianProduct does (the same signed zeros).
      const double udldot = u.dot(Vec3::Zero());
      double* df = split ? &perSpring_[3 * k] : dfLocal;
      springSymmetricTerm(s, u, at(v, s.a) - at(v, s.b), udldot, transverse, df);
      if (split) {
        acts_[k] = 1;
      } else {
        at(kv, s.a) += at(df, 0);
        at(kv, s.b) -= at(df, 0);
      }
    }
  });
  if (split) gather(perSpring_.data(), 3, kv);
}

namespace {
// f_a += fa, f_b -= fa and (kv non-null) kv_a += df, kv_b -= df, spring after spring, for the
// springs that act (terms 4 per spring, as applyAndPrepareImplicit keeps them).
void scatterStepTerms(const SpringDef* springs, std::size_t n, const std::uint8_t* acts,
                      const double* fa4, const double* df4, double* __restrict f,
                      double* __restrict kv) {
  for (std::size_t k = 0; k < n; ++k) {
    if (!acts[k]) continue;
    const SpringDef& s = springs[k];
    at(f, s.a) += at(&fa4[4 * k], 0);
    at(f, s.b) -= at(&fa4[4 * k], 0);
    if (!kv) continue;
    at(kv, s.a) += at(&df4[4 * k], 0);
    at(kv, s.b) -= at(&df4[4 * k], 0);
  }
}
}  // namespace

void DampedSprings::applyAndPrepareImplicit(ParticleSystem& ps, double h, double* kv) {
  // The terms of every spring (sim/fast/spring_step_terms.h), each spring independently, then
  // f and kv summed as apply and prepareImplicit sum them: in spring order on one part, else
  // gathered per particle.
  const std::size_t n = springs_.size();
  if (slot_.size() != n) buildProductOrder();
  const bool split = parallel::parts(n, kGrainSprings) > 1;
  if (split && incEntry_.size() != 2 * n) buildIncidence();
  lin_.resize(n);
  acts_.resize(n);
  forceTerms_.resize(4 * n);
  if (kv) stiffnessTerms_.resize(4 * n);
  const fast::SpringStepTerms out{forceTerms_.data(), kv ? stiffnessTerms_.data() : nullptr,
                                  acts_.data(), lin_.data(), slot_.data()};
  const double* x = ps.x.data();
  const double* v = ps.v.data();
  parallel::forRange(n, kGrainSprings, [&](std::size_t b, std::size_t e) {
    fast::springStepTerms(springs_.data(), b, e, x, v, h, out);
  });
  double* f = ps.f.data();
  if (split) {
    gather(forceTerms_.data(), 4, f);
    if (kv) gather(stiffnessTerms_.data(), 4, kv);
    return;
  }
  scatterStepTerms(springs_.data(), n, acts_.data(), forceTerms_.data(), stiffnessTerms_.data(), f,
                   kv);
}

namespace {
// C (p_a - p_b) of one linearised spring.
template <typename Lin>
inline void systemTerm(const Lin& L, std::size_t a, std::size_t b, const double* p, double* q) {
  const Eigen::Map<const Vec3> u(L.u);
  const Vec3 d = at(p, a) - at(p, b);
  at(q, 0) = L.alpha * u.dot(d) * u + L.beta * d;  // (α u uᵀ + β I) d
}
// out_a += C (p_a - p_b), out_b -= C (p_a - p_b), spring after spring. Two springs at a time:
// both terms are computed before either is added, so the arithmetic of the second overlaps
// the additions of the first (p and out do not alias), which in spring order would wait on
// each other wherever consecutive springs share a particle. The additions into out stay
// in spring order: the same bits as one spring at a time.
template <typename Lin>
void scatterSystemProduct(const Lin* lin, std::size_t count, const double* __restrict p,
                          double* __restrict out) {
  std::size_t k = 0;
  for (; k + 2 <= count; k += 2) {
    const Lin& L0 = lin[k];
    const Lin& L1 = lin[k + 1];
    double q0[3], q1[3];
    systemTerm(L0, L0.a, L0.b, p, q0);
    systemTerm(L1, L1.a, L1.b, p, q1);
    at(out, L0.a) += at(q0, 0);
    at(out, L0.b) -= at(q0, 0);
    at(out, L1.a) += at(q1, 0);
    at(out, L1.b) -= at(q1, 0);
  }
  for (; k < count; ++k) {
    const Lin& L = lin[k];
    double q[3];
    systemTerm(L, L.a, L.b, p, q);
    at(out, L.a) += at(q, 0);
    at(out, L.b) -= at(q, 0);
  }
}
}  // namespace

void DampedSprings::buildProductOrder() const {
  // Node blocks: [k·n/K, (k+1)·n/K) for the n particles the springs touch. lin_ holds first
  // every block's interior springs (both ends in it), block after block, then the springs
  // between blocks; each group in fast::levelOrder (the same sums as spring order).
  std::size_t touched = 0;
  for (const SpringDef& sp : springs_) touched = std::max({touched, sp.a + 1, sp.b + 1});
  const std::size_t blocks = springs_.size() >= kBlockedProductSprings ? kProductBlocks : 1;
  const auto blockOf = [&](std::size_t i) { return i * blocks / touched; };
  std::vector<std::size_t> count(blocks + 1, 0);
  for (const SpringDef& sp : springs_) {
    const std::size_t ba = blockOf(sp.a);
    ++count[ba == blockOf(sp.b) ? ba : blocks];
  }
  blockStart_.assign(blocks + 1, 0);
  for (std::size_t k = 1; k <= blocks; ++k) blockStart_[k] = blockStart_[k - 1] + count[k - 1];
  std::vector<std::vector<std::size_t>> group(blocks + 1);
  for (std::size_t g = 0; g <= blocks; ++g) group[g].reserve(count[g]);
  for (std::size_t j = 0; j < springs_.size(); ++j) {
    const std::size_t ba = blockOf(springs_[j].a);
    group[ba == blockOf(springs_[j].b) ? ba : blocks].push_back(j);
  }
  slot_.resize(springs_.size());
  std::vector<std::uint32_t> ea, eb;
  for (std::size_t g = 0; g <= blocks; ++g) {
    ea.clear(), eb.clear();
    for (const std::size_t j : group[g]) {
      ea.push_back(static_cast<std::uint32_t>(springs_[j].a));
      eb.push_back(static_cast<std::uint32_t>(springs_[j].b));
    }
    const std::vector<std::uint32_t> rank = fast::levelOrder(ea, eb, touched);
    for (std::size_t k = 0; k < group[g].size(); ++k)
      slot_[group[g][k]] = static_cast<std::uint32_t>(blockStart_[g] + rank[k]);
  }
}

void DampedSprings::addSystemProduct(const double* p, double* out) const {
  // The blocks' interior springs touch disjoint particles, so the blocks run in parallel; then
  // the springs between blocks. Which thread runs a block changes nothing: every particle gets
  // its block's springs in order, then its springs to other blocks in order, on any number of
  // threads.
  const std::size_t blocks = blockStart_.size() - 1;
  parallel::forRange(blocks, 1, [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k)
      scatterSystemProduct(lin_.data() + blockStart_[k], blockStart_[k + 1] - blockStart_[k], p,
                           out);
  });
  scatterSystemProduct(lin_.data() + blockStart_[blocks], lin_.size() - blockStart_[blocks], p,
                       out);
}

void DampedSprings::usePortableProduct(bool on) { fast::usePortableSpringProduct(on); }

void DampedSprings::addSystemProductPadded(const double* p4, double* out4) const {
  // The blocks in the order of addSystemProduct, on this thread: ParticleSystem uses this
  // form only for systems that fit in cache, where handing blocks to another core costs more
  // than it saves (docs/notes-sim.md#padded-product).
  const std::size_t blocks = blockStart_.size() - 1;
  for (std::size_t k = 0; k < blocks; ++k)
    fast::scatterSpringsPadded(lin_.data() + blockStart_[k], blockStart_[k + 1] - blockStart_[k],
                               p4, out4);
  fast::scatterSpringsPadded(lin_.data() + blockStart_[blocks], lin_.size() - blockStart_[blocks],
                             p4, out4);
}

void DampedSprings::addDiagonalBlocks(double* blocks) const {
  for (std::size_t k = 0; k < springs_.size(); ++k) {
    double c[6];
    packedSpringBlock(lin_[slot_[k]], c);
    for (const std::size_t i : {springs_[k].a, springs_[k].b})
      for (int e = 0; e < 6; ++e) blocks[6 * i + static_cast<std::size_t>(e)] += c[e];
  }
}

bool DampedSprings::addSystemEdges(std::vector<SystemEdge>& edges) const {
  edges.reserve(edges.size() + springs_.size());
  for (std::size_t k = 0; k < springs_.size(); ++k) {
    double c[6];
    packedSpringBlock(lin_[slot_[k]], c);
    edges.push_back({static_cast<std::uint32_t>(springs_[k].a),
                     static_cast<std::uint32_t>(springs_[k].b),
                     {c[0], c[1], c[2], c[3], c[4], c[5]}});
  }
  return true;
}

}  // namespace partsim
