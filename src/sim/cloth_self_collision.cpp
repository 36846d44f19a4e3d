#include "sim/cloth_self_collision.h"

#include <algorithm>
#include <cmath>

#include "core/stopwatch.h"
#include "sim/particle_system.h"
#include "sim/unit_normal.h"

namespace partsim {
namespace {

double dot(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Pairs are kept when they come within this multiple of their minimum distance during the
// step: the margin catches the pairs that the pushes of other pairs move closer.
constexpr double kReach = 1.5;
// The broadphase's relative margin over the radii it needs, for rounding.
constexpr double kBroadMargin = 1e-6;
// A pair at most this many minimum distances apart is in contact (resting on each other);
// one whose particles rested on the cloth in the last step stays so up to kContactKeep.
constexpr double kContact = 1.01;
constexpr double kContactKeep = 1.1;

}  // namespace

ClothSelfCollision::ClothSelfCollision(const ParticleSystem& ps, const std::vector<Cloth>& cloths) {
  constexpr auto kNone = static_cast<std::uint32_t>(-1);
  std::vector<std::uint32_t> local(ps.count(), kNone);
  for (std::size_t c = 0; c < cloths.size(); ++c) {
    thickness_.push_back(cloths[c].thickness);
    for (std::size_t i = cloths[c].first; i < cloths[c].first + cloths[c].count; ++i) {
      local[i] = static_cast<std::uint32_t>(global_.size());
      global_.push_back(i);
      cloth_.push_back(static_cast<std::uint32_t>(c));
      rest_.insert(rest_.end(), &ps.x[3 * i], &ps.x[3 * i] + 3);
    }
  }
  // The spring partners of each particle, as sorted lists (compressed rows).
  const std::size_t n = global_.size();
  adjStart_.assign(n + 1, 0);
  for (const Cloth& c : cloths)
    for (const auto& [a, b] : c.joined) ++adjStart_[local[a] + 1], ++adjStart_[local[b] + 1];
  for (std::size_t l = 0; l < n; ++l) adjStart_[l + 1] += adjStart_[l];
  adj_.resize(adjStart_[n]);
  std::vector<std::uint32_t> fill(adjStart_.begin(), adjStart_.end() - 1);
  for (const Cloth& c : cloths)
    for (const auto& [a, b] : c.joined) {
      adj_[fill[local[a]]++] = local[b];
      adj_[fill[local[b]]++] = local[a];
    }
  for (std::size_t l = 0; l < n; ++l)
    std::sort(adj_.begin() + adjStart_[l], adj_.begin() + adjStart_[l + 1]);
  buildJoinedMasks();
  for (auto* v : {&x0_, &d_, &mid_, &y_, &push_, &dv_, &restNormal_}) v->resize(3 * n);
  radius_.assign(n, 0.0);
  if (!thickness_.empty()) tMax_ = *std::max_element(thickness_.begin(), thickness_.end());
  involved_.assign(n, 0);
  touches_.assign(n, 0);
  movedAt_.assign(n, 0);
  moved_.assign(n, 0.0);
  onCloth_.assign(n, 0);
}

void ClothSelfCollision::beginStep(const ParticleSystem& ps) {
  for (std::size_t l = 0; l < global_.size(); ++l)
    std::copy_n(&ps.x[3 * global_[l]], 3, &x0_[3 * l]);
}

void ClothSelfCollision::apply(ParticleSystem& ps) {
  Stopwatch sw;
  const double cpu0 = threadCpuSeconds();
  findPairs(ps);
  lastSubsteps = pairs_.empty() ? 0 : substeps();
  if (lastSubsteps > 0) {
    separate(ps, lastSubsteps);
    dampApproach(ps);
  }
  seconds += sw.seconds();
  cpuSeconds += threadCpuSeconds() - cpu0;
}

void ClothSelfCollision::markRestingContacts(ParticleSystem& ps, bool collidersCleared) {
  Stopwatch sw;
  const double cpu0 = threadCpuSeconds();
  markContacts(ps, collidersCleared);
  seconds += sw.seconds();  // the stage's time too
  cpuSeconds += threadCpuSeconds() - cpu0;
}

void ClothSelfCollision::markContacts(ParticleSystem& ps, bool collidersCleared) {
  // The last step's marks go (the colliders cleared every contact already, if there are
  // any); onCloth_ still flags them, for the hysteresis below.
  if (!collidersCleared)
    for (const std::uint32_t l : marked_) ps.resting[global_[l]] = 0;
  std::swap(marked_, lastMarked_);
  marked_.clear();
  const auto forgetLast = [&] {
    for (const std::uint32_t l : lastMarked_) onCloth_[l] = 0;
  };
  if (lastSubsteps == 0) return forgetLast();
  // A pair is in contact when it was pushed in this step, or is still at about its minimum
  // distance (1 %; 10 % for a pair that was resting already, so that a contact does not
  // blink on and off between steps).
  for (const std::uint32_t l : involvedList_) std::fill_n(&restNormal_[3 * l], 3, 0.0);
  for (const Pair& p : pairs_) {
    double n[3];
    for (int k = 0; k < 3; ++k) n[k] = ps.x[3 * global_[p.b] + k] - ps.x[3 * global_[p.a] + k];
    const double len = std::sqrt(dot(n, n));
    const double keep = onCloth_[p.a] || onCloth_[p.b] ? kContactKeep : kContact;
    if (len == 0.0 || (!p.touched && len > keep * p.minDistance)) continue;
    for (int k = 0; k < 3; ++k) {
      restNormal_[3 * p.b + k] += n[k] / len;  // towards b, away from a
      restNormal_[3 * p.a + k] -= n[k] / len;
    }
  }
  forgetLast();
  for (const std::uint32_t l : involvedList_) {
    const std::size_t g = global_[l];
    const double* n = &restNormal_[3 * l];
    const double len = std::sqrt(dot(n, n));
    if (ps.resting[g] || ps.invMass[g] == 0.0 || !(len > 0.0)) continue;  // a collider's first
    ps.resting[g] = 1;
    for (int k = 0; k < 3; ++k) ps.contact[g].normal[k] = static_cast<float>(n[k] / len);
    ps.contact[g].friction = static_cast<float>(kFriction);
    if (!ps.moreContacts.empty()) ps.moreContacts[g].count = 0;  // this one surface only
    marked_.push_back(l);
    onCloth_[l] = 1;
  }
  if (!marked_.empty()) ps.contactsEnabled = true;
}

void ClothSelfCollision::setRestingMarks(const std::vector<std::uint32_t>& marks) {
  for (const std::uint32_t l : marked_) onCloth_[l] = 0;
  marked_ = marks;
  for (const std::uint32_t l : marked_) onCloth_[l] = 1;
}

void ClothSelfCollision::buildJoinedMasks() {
  // The distinct offsets b - a > 0 of the joined pairs; a grid cloth's stencil has few.
  std::vector<std::uint32_t> offsets;
  const std::size_t n = global_.size();
  for (std::uint32_t a = 0; a < n; ++a)
    for (std::uint32_t e = adjStart_[a]; e < adjStart_[a + 1]; ++e)
      if (adj_[e] > a) offsets.push_back(adj_[e] - a);
  std::sort(offsets.begin(), offsets.end());
  offsets.erase(std::unique(offsets.begin(), offsets.end()), offsets.end());
  if (offsets.size() > 64) return;  // then joined() searches adj_
  // One entry per offset up to the largest, and a last one (0) for all offsets beyond.
  offsetBit_.assign(offsets.empty() ? 1 : offsets.back() + 2, 0);
  for (std::size_t k = 0; k < offsets.size(); ++k) offsetBit_[offsets[k]] = std::uint64_t{1} << k;
  joinedMask_.assign(n, 0);
  for (std::uint32_t a = 0; a < n; ++a)
    for (std::uint32_t e = adjStart_[a]; e < adjStart_[a + 1]; ++e)
      if (adj_[e] > a) joinedMask_[a] |= offsetBit_[adj_[e] - a];
}

bool ClothSelfCollision::joinedInAdj(std::uint32_t a, std::uint32_t b) const {
  return std::binary_search(adj_.begin() + adjStart_[a], adj_.begin() + adjStart_[a + 1], b);
}

double ClothSelfCollision::minDistance(std::uint32_t a, std::uint32_t b) const {
  const double ta = thickness_[cloth_[a]], tb = thickness_[cloth_[b]];
  if (cloth_[a] != cloth_[b]) return 0.5 * (ta + tb);  // two cloths: half of each
  // Müller's rule: a pair closer at rest than the thickness keeps its rest distance.
  const double* ra = &rest_[3 * a];
  const double* rb = &rest_[3 * b];
  const double d[3] = {rb[0] - ra[0], rb[1] - ra[1], rb[2] - ra[2]};
  // Farther than ta at rest: ta, without the root (in IEEE arithmetic sqrt(fl(ta²)) = ta, so
  // d² >= fl(ta²) gives sqrt(d²) >= ta: the same value as the min).
  const double d2 = dot(d, d);
  return d2 >= ta * ta ? ta : std::min(ta, std::sqrt(d2));
}

void ClothSelfCollision::findPairs(const ParticleSystem& ps) {
  // The mean positions at the start and the end of the step: relative motion is the same
  // seen from the mean, and a cloth falling as a whole moves little relative to it.
  double mean0[3] = {0, 0, 0}, mean1[3] = {0, 0, 0};
  const std::size_t n = global_.size();
  for (std::size_t l = 0; l < n; ++l)
    for (int k = 0; k < 3; ++k) {
      mean0[k] += x0_[3 * l + k];
      mean1[k] += ps.x[3 * global_[l] + k];
    }
  for (int k = 0; k < 3; ++k)
    mean0[k] /= static_cast<double>(n), mean1[k] /= static_cast<double>(n);
  const double mean[3] = {mean1[0] - mean0[0], mean1[1] - mean0[1], mean1[2] - mean0[2]};
  // Each particle's motion over the step, how far that is from the mean motion, and its
  // broadphase sphere: a pair whose relative path p0 + s r (s in [0, 1]) comes within
  // kReach × its minimum distance md is at s = 1/2 less than kReach md + |r| / 2 apart, and
  // |r| <= moved_a + moved_b, so the spheres about the halfway points (relative to the mean)
  // of radius (kReach tMax + moved) / 2 overlap (md <= tMax; the margin covers rounding).
  for (std::size_t l = 0; l < n; ++l) {
    double d[3];
    for (int k = 0; k < 3; ++k) {
      d_[3 * l + k] = ps.x[3 * global_[l] + k] - x0_[3 * l + k];
      d[k] = d_[3 * l + k] - mean[k];
      mid_[3 * l + k] = x0_[3 * l + k] + 0.5 * d[k];
    }
    moved_[l] = std::sqrt(dot(d, d));
    radius_[l] = 0.5 * (kReach * tMax_ + moved_[l]) * (1.0 + kBroadMargin);
  }
  hash_.findOverlaps(mid_.data(), radius_.data(), n, hashPairs_);
  candidates += static_cast<long long>(hashPairs_.size());
  dropJoinedAndFar();
  pairs_.clear();
  mostRelative_ = 0.0;
  for (const SpatialHash::Pair& hp : hashPairs_) addIfNear(ps, hp.a, hp.b);
  sortPairs();
}

void ClothSelfCollision::dropJoinedAndFar() {
  // Most of the broadphase's pairs are spring neighbours: they, and the pairs out of reach on
  // addIfNear's bound with md <= tMax (|p0| >= kReach tMax + moved_a + moved_b, so also
  // >= kReach md + moved_a + moved_b), leave the list here, without a branch per pair.
  std::size_t kept = 0;
  for (const SpatialHash::Pair& hp : hashPairs_) {
    const std::uint32_t a = hp.a, b = hp.b;
    double p0[3];
    for (int k = 0; k < 3; ++k) p0[k] = x0_[3 * b + k] - x0_[3 * a + k];
    const double far = kReach * tMax_ + moved_[a] + moved_[b];
    hashPairs_[kept] = hp;
    kept += (dot(p0, p0) < far * far) & !joined(a, b);
  }
  hashPairs_.resize(kept);
}

void ClothSelfCollision::addIfNear(const ParticleSystem& ps, std::uint32_t a, std::uint32_t b) {
  // Not tested: a pair joined by a spring (dropJoinedAndFar dropped them), two pinned
  // particles, one coincident at rest.
  if (ps.invMass[global_[a]] == 0.0 && ps.invMass[global_[b]] == 0.0) return;
  const double md = minDistance(a, b);
  if (!(md > 0.0)) return;
  // Narrowphase: the closest approach of the linear relative motion p(s) = p0 + s r,
  // s in [0, 1], from the step-start positions; kept when within kReach × md.
  // |p0 + s r| >= |p0| - |r| and |r| <= |d_a - mean| + |d_b - mean|: many pairs are out of
  // reach on that bound alone.
  double p0[3];
  for (int k = 0; k < 3; ++k) p0[k] = x0_[3 * b + k] - x0_[3 * a + k];
  const double bound = kReach * md + moved_[a] + moved_[b];
  if (dot(p0, p0) >= bound * bound) return;
  double r[3];
  for (int k = 0; k < 3; ++k) r[k] = d_[3 * b + k] - d_[3 * a + k];
  const double rr = dot(r, r);
  const double s = rr > 0.0 ? std::clamp(-dot(p0, r) / rr, 0.0, 1.0) : 0.0;
  const double c[3] = {p0[0] + s * r[0], p0[1] + s * r[1], p0[2] + s * r[2]};
  if (dot(c, c) >= kReach * kReach * md * md) return;
  pairs_.push_back({a, b, md, false, 0});
  mostRelative_ = std::max(mostRelative_, std::sqrt(rr) / md);
}

void ClothSelfCollision::sortPairs() {
  // In (a, b) order, whatever order the broadphase found them in (the pushes are
  // Gauss–Seidel: the order matters): a radix sort, by b and then (stable) by a, each pass a
  // counting sort.
  const std::size_t n = global_.size();
  const auto pass = [&](auto key, std::vector<Pair>& from, std::vector<Pair>& to) {
    pairStart_.assign(n + 1, 0);
    for (const Pair& p : from) ++pairStart_[key(p) + 1];
    for (std::size_t l = 0; l < n; ++l) pairStart_[l + 1] += pairStart_[l];
    to.resize(from.size());
    for (const Pair& p : from) to[pairStart_[key(p)]++] = p;
  };
  pass([](const Pair& p) { return p.b; }, pairs_, sorted_);
  pass([](const Pair& p) { return p.a; }, sorted_, pairs_);
}

int ClothSelfCollision::substeps() const {
  // No pair moves more than half its minimum distance relative to each other per substep.
  const double k = std::ceil(2.0 * mostRelative_);
  return static_cast<int>(std::clamp(k, 1.0, static_cast<double>(kMaxSubsteps)));
}

bool ClothSelfCollision::held(const ParticleSystem& ps, std::size_t g, const double* dir) {
  // Resting on a collider (at the last step's collisions) and pressed into it along dir.
  if (!ps.resting[g]) return false;
  double nc[3];
  unitNormal(ps.contact[g].normal, nc);
  return dot(dir, nc) < 0.0;
}

bool ClothSelfCollision::push(const ParticleSystem& ps, Pair& p) {
  // Müller's position correction: a pair closer than its minimum distance d is moved apart
  // along the line between them to exactly d, each particle by its share w_i / (w_a + w_b);
  // a particle held by its collider against the push takes none (w_i = 0).
  double* ya = &y_[3 * p.a];
  double* yb = &y_[3 * p.b];
  double e[3] = {yb[0] - ya[0], yb[1] - ya[1], yb[2] - ya[2]};
  const double d2 = dot(e, e);
  if (d2 >= p.minDistance * p.minDistance) return false;
  double d = std::sqrt(d2);
  if (d < 1e-9 * p.minDistance) {  // coincident: apart along their separation at the start
    for (int k = 0; k < 3; ++k) e[k] = x0_[3 * p.b + k] - x0_[3 * p.a + k];
    d = std::sqrt(dot(e, e));
    if (d == 0.0) return false;
    for (double& c : e) c *= 1e-9 * p.minDistance / d;  // as if 1e-9 d apart
    d = 1e-9 * p.minDistance;
  }
  for (double& c : e) c /= d;  // unit, from a to b
  const double minusE[3] = {-e[0], -e[1], -e[2]};
  const std::size_t ga = global_[p.a], gb = global_[p.b];
  const double wa = held(ps, ga, minusE) ? 0.0 : ps.invMass[ga];
  const double wb = held(ps, gb, e) ? 0.0 : ps.invMass[gb];
  if (wa + wb == 0.0) return false;
  const double gap = p.minDistance - d;
  for (int k = 0; k < 3; ++k) {
    const double da = -wa / (wa + wb) * gap * e[k], db = wb / (wa + wb) * gap * e[k];
    ya[k] += da;
    yb[k] += db;
    push_[3 * p.a + k] += da;
    push_[3 * p.b + k] += db;
  }
  p.touched = true;
  return true;
}

void ClothSelfCollision::separate(ParticleSystem& ps, int substeps) {
  // The particles of the pairs, ascending.
  for (const Pair& p : pairs_) involved_[p.a] = involved_[p.b] = 1;
  involvedList_.clear();
  for (std::uint32_t l = 0; l < involved_.size(); ++l)
    if (involved_[l]) involvedList_.push_back(l);
  for (const std::uint32_t l : involvedList_) {
    involved_[l] = 0;
    std::fill_n(&push_[3 * l], 3, 0.0);
  }
  // Replay the step: substep k puts each particle at x0 + (k/K)(x1 - x0) plus the pushes so
  // far (the last exactly at x1 plus them), then pushes apart the pairs too close.
  for (int k = 1; k <= substeps; ++k) {
    const double s = static_cast<double>(k) / substeps;
    for (const std::uint32_t l : involvedList_)
      for (int c = 0; c < 3; ++c) {
        const double x1 = ps.x[3 * global_[l] + c], x0 = x0_[3 * l + c];
        y_[3 * l + c] = (k == substeps ? x1 : x0 + s * (x1 - x0)) + push_[3 * l + c];
      }
    // Up to kIterations sweeps; a sweep that pushes nothing leaves the positions as they
    // were, so every later one would too. A pair found apart stays apart until a push moves
    // one of its particles (push depends on their positions alone), so later sweeps skip it
    // until then: pushes are counted, each particle keeps the count at its last push and
    // each pair the count when it was last found apart.
    for (const std::uint32_t l : involvedList_) movedAt_[l] = 0;
    std::uint32_t pushes = 0;
    for (int it = 0; it < kIterations; ++it) {
      bool pushed = false;
      for (Pair& p : pairs_) {
        if (it > 0 && skipApartPairs && movedAt_[p.a] <= p.apartAt && movedAt_[p.b] <= p.apartAt)
          continue;
        ++pushTests;
        if (push(ps, p)) {
          pushed = true;
          movedAt_[p.a] = movedAt_[p.b] = ++pushes;
          p.apartAt = 0;  // not apart yet: the next sweep tests it again
        } else {
          p.apartAt = pushes;
        }
      }
      if (!pushed) break;
    }
  }
  // The pushed particles take their new positions.
  for (const std::uint32_t l : involvedList_) {
    const double* pl = &push_[3 * l];
    if (pl[0] != 0.0 || pl[1] != 0.0 || pl[2] != 0.0)
      std::copy_n(&y_[3 * l], 3, &ps.x[3 * global_[l]]);
  }
  for (const Pair& p : pairs_) contacts += p.touched;
}

void ClothSelfCollision::dampApproach(ParticleSystem& ps) {
  // Jacobi over the pairs that touched, kVelocityIterations times: every pair's velocity
  // change is found from the same velocities, then each is applied scaled by 1/c, c the
  // larger count of touched pairs of its two particles. The changes at each particle then add
  // up to at most one pair's worth (weights summing to <= 1), so with each pair's own change
  // lowering the kinetic energy so does their sum (convexity), and each stays equal and
  // opposite. Unlike Gauss–Seidel the result does not depend on the pairs' order: a particle
  // resting on four others below it ends at rest, not drifting off to one side.
  for (const Pair& p : pairs_)
    if (p.touched) ++touches_[p.a], ++touches_[p.b];
  // An iteration in which no pair approaches changes no velocity (it adds zeros), so every
  // later one would be the same: the iterations stop after it.
  for (int it = 0; it < kVelocityIterations; ++it) {
    for (const std::uint32_t l : involvedList_) std::fill_n(&dv_[3 * l], 3, 0.0);
    bool approaching = false;
    for (const Pair& p : pairs_) {
      if (!p.touched) continue;
      double da[3], db[3];
      if (!pairImpulse(ps, p, da, db)) continue;
      approaching = true;
      const double w = 1.0 / std::max(touches_[p.a], touches_[p.b]);
      for (int k = 0; k < 3; ++k) dv_[3 * p.a + k] += w * da[k], dv_[3 * p.b + k] += w * db[k];
    }
    for (const std::uint32_t l : involvedList_)
      for (int k = 0; k < 3; ++k) ps.v[3 * global_[l] + k] += dv_[3 * l + k];
    if (!approaching) break;
  }
  for (const std::uint32_t l : involvedList_) touches_[l] = 0;
}

bool ClothSelfCollision::pairImpulse(const ParticleSystem& ps, const Pair& p, double* dva,
                                     double* dvb) const {
  const std::size_t ga = global_[p.a], gb = global_[p.b];
  double n[3], u[3];
  for (int k = 0; k < 3; ++k) {
    n[k] = ps.x[3 * gb + k] - ps.x[3 * ga + k];
    u[k] = ps.v[3 * gb + k] - ps.v[3 * ga + k];  // relative velocity of b seen from a
  }
  const double len = std::sqrt(dot(n, n));
  if (len == 0.0) return false;
  for (double& c : n) c /= len;
  const double un = dot(u, n);
  if (un >= 0.0) return false;  // separating already
  // Bridson et al. 2002, section 7.1: the inelastic impulse removes the approaching normal
  // velocity, Δu_N = -u_N; friction then scales the tangential relative velocity by
  // max(0, 1 - μ |Δu_N| / |u_T|) (Coulomb: at most μ times the normal impulse).
  double du[3];
  double ut[3];
  for (int k = 0; k < 3; ++k) ut[k] = u[k] - un * n[k];
  const double utLen = std::sqrt(dot(ut, ut));
  const double keep = utLen > 0.0 ? std::max(0.0, 1.0 - kFriction * -un / utLen) : 1.0;
  for (int k = 0; k < 3; ++k) du[k] = -un * n[k] + (keep - 1.0) * ut[k];  // change of u
  // Shared by inverse mass, equal and opposite impulses (each lowers |u|, so the kinetic
  // energy). A partner held by its collider against it (resting, pressed in) takes none, as
  // long as that slows the other one down (so no energy comes from the held one's motion).
  const double wa = ps.invMass[ga], wb = ps.invMass[gb];
  const double minusN[3] = {-n[0], -n[1], -n[2]};
  double sa = wa + wb > 0.0 ? wa / (wa + wb) : 0.0, sb = 1.0 - sa;
  const auto slower = [&](std::size_t g, double sign) {  // |v + sign du| <= |v|
    const double* v = &ps.v[3 * g];
    const double after[3] = {v[0] + sign * du[0], v[1] + sign * du[1], v[2] + sign * du[2]};
    return dot(after, after) <= dot(v, v);
  };
  if (wa > 0.0 && held(ps, gb, n) && !held(ps, ga, minusN) && slower(ga, -1.0))
    sa = 1.0, sb = 0.0;
  else if (wb > 0.0 && held(ps, ga, minusN) && !held(ps, gb, n) && slower(gb, 1.0))
    sa = 0.0, sb = 1.0;
  if (wa + wb == 0.0) return false;
  for (int k = 0; k < 3; ++k) dva[k] = -sa * du[k], dvb[k] = sb * du[k];
  return true;
}

}  // namespace partsim
