#include "sim/particle_contacts.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <limits>

#include "core/fast_paths.h"
#include "core/parallel.h"
#include "core/stopwatch.h"
#include "sim/fast/plane_distance.h"
#include "sim/fast/swept_filter.h"
#include "sim/particle_system.h"

namespace partsim {
namespace {

// Spheres within kSlop·(r_i + r_j) of touching count as touching (an impact, or a resting
// contact left exactly touching by the last step, despite rounding). Spheres whose path comes
// within kMargin·(r_i + r_j) are contacts too (speculative: they act only if the solve would
// close the gap), so that a pair pushed together by the other contacts' impulses within the
// step — a resting stack, where every pair is barely apart or barely touching — is solved
// in the same step.
constexpr double kSlop = 1e-6;
constexpr double kMargin = 0.05;
// The projection leaves overlaps below kOverlap·(r_i + r_j) alone (and stops when none is
// left): correcting what rounding and the unconverged solve leave each step is not worth
// a sweep.
constexpr double kOverlap = 1e-4;
// Centres closer than kCoincident·(r_i + r_j) are moved apart along the contact's normal (their
// offset gives no direction).
constexpr double kCoincident = 1e-9;
constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr std::size_t kChunkBodies = 1024;  // fixed detection chunks (parallel.h)
constexpr std::size_t kGrainContacts = 2048;
constexpr std::size_t kTileChunks = 1;  // detection chunks per tile of the sweeps, at least

double dot(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// The fast paths of the phases around the sweeps (sim/fast/contact_phases.cpp: colour(),
// scheduleLevels(), storeImpulses(), findRuns() in parallel, with the reference's bits). On
// one thread the reference is the same bits at less cost (no per-chunk tables, no copies of
// the chunks' bodies), so they run only on more.
bool fastPhases() { return fast::enabled() && parallel::threads() > 1; }

}  // namespace

void ParticleContacts::addCollider(Collider& c, ContactParams surface) {
  statics_.push_back({&c, surface});
  staticFriction_.push_back(surface.friction);
}

void ParticleContacts::addGroup(std::size_t first, std::size_t count) {
  groups_.emplace_back(first, first + count);
}

void ParticleContacts::step(ParticleSystem& ps, const double* x0, double h, double restSpeed) {
  Stopwatch sw;
  if (ps.count() == 0 || !(h > 0.0)) {
    ps.contactImpulses.clear();
    return;
  }
  ids_ = ps.id.data();
  stop_ = ps.stop;
  gatherBodies(ps, x0, h);
  findRuns(ps);
  findContacts(h, &ps.contactImpulses);  // each chunk's contacts warm-started as found
  colour();
  scheduleLevels();
  collisionPass(h, restSpeed);
  contactPass(h);
  positionPass(h);
  scatter(ps);
  storeImpulses(ps);
  for (std::size_t s = 0; s < statics_.size(); ++s)
    statics_[s].collider->contacts += staticCounts_[s];
  lastContacts = static_cast<long long>(contacts_.size());
  lastTiles = tileStart_.size() - 1;
  contacts += lastContacts;
  seconds += sw.seconds();
}

void ParticleContacts::separate(ParticleSystem& ps, int rounds) {
  if (ps.count() == 0) return;
  ids_ = ps.id.data();
  for (int round = 0; round < rounds; ++round) {
    gatherBodies(ps, ps.x.data(), 0.0);  // h = 0: only what touches now
    findContacts(0.0, nullptr);
    colour();
    scheduleLevels();
    const double tolerance = kOverlap * 2.0 * rMax_;
    if (std::none_of(contacts_.begin(), contacts_.end(),
                     [&](const Contact& c) { return c.gap < -tolerance; }))
      return;
    projectAll();
    scatter(ps);  // the velocities are unchanged
  }
}

std::vector<ParticleContacts::Detected> ParticleContacts::detect(const ParticleSystem& ps,
                                                                 const double* x0, double h) {
  ids_ = ps.id.data();
  stop_ = nullptr;
  gatherBodies(ps, x0, h);
  findContacts(h, nullptr);
  std::vector<Detected> all;
  for (const auto& chunk : chunkContacts_)
    for (const Found& f : chunk)
      all.push_back({f.c.i,
                     f.c.j,
                     {f.c.n[0], f.c.n[1], f.c.n[2]},
                     f.c.gap,
                     f.info.toi,
                     f.info.e,
                     f.info.plane,
                     f.info.keyA,
                     f.info.keyB,
                     f.info.low,
                     f.info.surface});
  return all;
}

// --- 1. detection ------------------------------------------------------------------------

void ParticleContacts::gatherBodies(const ParticleSystem& ps, const double* x0, double h) {
  const std::size_t n = ps.count();
  // The largest radius sets the cell (a pair's centres are at most one diameter apart when
  // touching); the largest displacement of the step widens every particle's search.
  struct Extremes {
    double r = 0.0, v2 = 0.0;
  };
  const Extremes m = parallel::reduceExact(
      n, parallel::kGrainParticles, Extremes{},
      [&](std::size_t b, std::size_t e) {
        Extremes r;
        for (std::size_t i = b; i < e; ++i) {
          r.r = std::max(r.r, static_cast<double>(ps.radius[i]));
          r.v2 = std::max(r.v2, dot(&ps.v[3 * i], &ps.v[3 * i]));
        }
        return r;
      },
      [](Extremes a, const Extremes& b) {
        return Extremes{std::max(a.r, b.r), std::max(a.v2, b.v2)};
      });
  rMax_ = m.r;
  dMax_ = h * std::sqrt(m.v2);
  dSlow_ = 0.25 * rMax_;
  grid_.build(x0, n, std::max(2.0 * rMax_, 1e-12));
  bodies_.resize(n);
  motion_.resize(n);
  shape_.resize(n);
  runDetection_ = !referenceDetection_ && fast::enabled();
  if (runDetection_) {  // the run detection's (sim/fast/swept_filter.h, plane_distance.h)
    rank_.resize(n);
    planes_.resize(statics_.size());
    for (std::size_t s = 0; s < statics_.size(); ++s)
      planes_[s] = dynamic_cast<const PlaneCollider*>(statics_[s].collider);
  }
  parallel::forRange(n, parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) {
      const std::uint32_t p = grid_.point(k);
      Body& B = bodies_[k];
      Motion& M = motion_[k];
      Shape& S = shape_[k];
      for (int d = 0; d < 3; ++d) {
        S.x[d] = x0[3 * p + d];
        M.v[d] = ps.v[3 * p + d];
        B.shift[d] = 0.0;
      }
      B.tau = 0.0;
      M.invMass = ps.invMass[p];
      S.radius = ps.radius[p];
      // A partner j can come near this body i in the step only if |x0_j − x0_i| <=
      // (r_i + r_j)(1 + margin) + h|v_i| + h|v_j|, with r_j <= rMax. A slow body (h|v| <=
      // dSlow) looks for slow partners only, as far as two slow ones can reach: each of a
      // slow pair finds the other. A fast one looks as far as the fastest can reach, and
      // finds every partner (the slow ones do not look for it).
      const double d = h * std::sqrt(dot(M.v, M.v));
      B.fast = d > dSlow_;
      B.reach = (1.0 + 2.0 * kMargin) * (S.radius + rMax_) + (B.fast ? d + dMax_ : 2.0 * dSlow_);
      B.particle = p;
      B.group = 0;
      for (std::size_t g = 0; g < groups_.size(); ++g)
        if (p >= groups_[g].first && p < groups_[g].second)
          B.group = static_cast<std::uint32_t>(g + 1);
      if (runDetection_) rank_[k] = B.fast ? static_cast<double>(k) : kInfinity;
    }
  });
}

void ParticleContacts::findContacts(double h,
                                    const std::vector<ParticleState::ContactImpulse>* stored) {
  // Fixed chunks of bodies, each with its own list, joined in chunk order: the same contacts
  // in the same order whatever the thread count.
  const std::size_t n = bodies_.size(), chunks = (n + kChunkBodies - 1) / kChunkBodies;
  chunkContacts_.resize(chunks);
  // The fast colour() reads each chunk's summary, made here while its records are in cache.
  chunksSummarised_ = fastPhases();
  if (chunksSummarised_) {
    chunkEnds_.resize(chunks);
    chunkLo_.resize(chunks);
    chunkHi_.resize(chunks);
  }
  parallel::forRange(chunks, 1, [&](std::size_t cb, std::size_t ce) {
    for (std::size_t c = cb; c < ce; ++c) {
      std::vector<Found>& out = chunkContacts_[c];
      out.clear();
      if (!isStopRequested(stop_)) {  // a long detection (many bodies): Ctrl-C skips the rest
        for (std::size_t k = c * kChunkBodies; k < std::min(n, (c + 1) * kChunkBodies); ++k) {
          findPairs(k, h, out);
          for (std::size_t s = 0; s < statics_.size(); ++s) findStatic(k, s, h, out);
        }
        if (stored) warmStart(*stored, out);
      }
      if (chunksSummarised_) summariseChunk(c);
    }
  });
}

void ParticleContacts::findPairs(std::size_t k, double h, std::vector<Found>& out) const {
  const Body& self = bodies_[k];
  const Shape& at = shape_[k];
  double lo[3], hi[3];
  for (int d = 0; d < 3; ++d) {
    lo[d] = at.x[d] - self.reach;
    hi[d] = at.x[d] + self.reach;
  }
  const double reach2 = self.reach * self.reach;
  // Slow: the slow partners after it (each slow pair once). Fast: the slow ones anywhere and
  // the fast ones after it. Beyond the reach: no contact (the cheap test first, on the packed
  // positions).
  const auto beyond = [&](std::size_t other) {
    const Shape& o = shape_[other];
    double r2 = 0.0;
    for (int d = 0; d < 3; ++d) r2 += (o.x[d] - at.x[d]) * (o.x[d] - at.x[d]);
    return r2 > reach2;
  };
  const std::size_t first = self.fast ? 0 : k + 1;
  if (!runDetection_) {  // one candidate at a time (the reference)
    grid_.forEachFrom(first, lo, hi, [&](std::size_t other) {
      if (!beyond(other)) pairContact(k, other, h, out);
    });
    return;
  }
  findPairsRun(k, h, out);
}

// A run of candidates at a time: the reach test, the slow/fast choice of partners and the
// swept test without a branch (sim/fast/swept_filter.h keeps the indices of those that pass),
// then the pair test on those: the same contacts in the same order. The reach is the tighter
// of the body's and the bound on the swept test's contacts
//   |d0| <= kTight·((1 + margin)(r_i + rMax) + h|v_i| + dPartner),
// dPartner the most a partner moves (a slow one: dSlow, the reach for slow candidates; a fast
// body's fast ones: dMax, its box). Why nothing the swept test keeps lies beyond it: with
// D = (1 + margin)(r_i + r_j) <= (1 + margin)(r_i + rMax) and |dv| = h|v_j − v_i| <= h|v_i| +
// h|v_j|, a pair with |d0| > (D + |dv|)(1 + δ), δ = 1e−3, has c = |d0|² − D² > 2δD² > 0 (no
// rounding flips its sign), and its first root s* >= (|d0| − D)/|dv| > 1 + δ. The computed
// root's error comes from the cancellation in b² − ac, |Δ√disc| <= |b|·√(3ε); as
// −b − √disc = ac/(|b| + √disc) >= ac/(2|b|) and b² <= a|d0|², its relative error is at most
// 2√(3ε)·|d0|²/c < 3.7e−8/(2δ) < 2e−5 < δ/2: the computed s stays above 1, and the pair test
// rejects it. kTight = 1 + δ covers the rounding of the bound itself (relative, of order ε).
void ParticleContacts::findPairsRun(std::size_t k, double h, std::vector<Found>& out) const {
  constexpr double kTight = 1.0 + 1e-3;
  const Body& self = bodies_[k];
  const Shape& at = shape_[k];
  const Motion& mv = motion_[k];
  const double moves = h * std::sqrt(dot(mv.v, mv.v));
  const auto reachFor = [&](double partner) {  // partner: the most a partner moves
    return std::min(self.reach, kTight * ((1.0 + kMargin) * (at.radius + rMax_) + moves + partner));
  };
  const double reach = reachFor(self.fast ? dMax_ : dSlow_), reachSlow = reachFor(dSlow_);
  double lo[3], hi[3];
  for (int d = 0; d < 3; ++d) {
    lo[d] = at.x[d] - reach;
    hi[d] = at.x[d] + reach;
  }
  static_assert(sizeof(Shape) == 4 * sizeof(double) && offsetof(Shape, radius) == 24 &&
                sizeof(Motion) == 4 * sizeof(double));
  const fast::SweptBodies bodies{shape_.data()->x, motion_.data()->v, rank_.data()};
  const fast::SweptProbe probe{{at.x[0], at.x[1], at.x[2]},
                               {mv.v[0], mv.v[1], mv.v[2]},
                               at.radius,
                               reach * reach,
                               reachSlow * reachSlow,
                               self.fast ? static_cast<double>(k) : fast::kSlowProbe,
                               h,
                               1.0 + kMargin};
  // The runs go to the filter in batches of at most kSweptBatch candidates (a longer run in
  // pieces), in the grid's order.
  fast::Run runs[fast::kSweptBatch];
  std::uint32_t passed[fast::kSweptBatch + 4];
  std::size_t count = 0, size = 0;
  const auto flush = [&] {
    const std::size_t m = fast::sweptCandidates(bodies, probe, runs, count, passed);
    for (std::size_t c = 0; c < m; ++c) pairContact(k, passed[c], h, out);
    count = size = 0;
  };
  grid_.forEachRunFrom(self.fast ? 0 : k + 1, lo, hi, [&](std::size_t b, std::size_t e) {
    while (b < e) {
      const std::size_t piece = std::min(e - b, fast::kSweptBatch - size);
      runs[count++] = {static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(b + piece)};
      size += piece;
      b += piece;
      if (size == fast::kSweptBatch) flush();
    }
  });
  if (count > 0) flush();
}

// The swept test of bodies k and other (within k's reach); a contact goes to out.
void ParticleContacts::pairContact(std::size_t k, std::size_t other, double h,
                                   std::vector<Found>& out) const {
  const Body& self = bodies_[k];
  if (other == k || (bodies_[other].fast && (!self.fast || other < k))) return;
  const std::size_t ka = std::min(k, other), kb = std::max(k, other);
  const Body &A = bodies_[ka], &B = bodies_[kb];
  const Shape &SA = shape_[ka], &SB = shape_[kb];
  const Motion &MA = motion_[ka], &MB = motion_[kb];
  if (MA.invMass == 0.0 && MB.invMass == 0.0) return;  // two pinned particles
  if (A.group != 0 && A.group == B.group) return;      // the same cloth
  // Swept test: d(s) = d0 + s·dv, the centres' offset along the step; the first s in
  // [0, 1] with |d(s)| <= R + margin (a contact), and with |d(s)| <= R + slop (an impact),
  // from |d(s)|² = (R + ·)².
  const double R = SA.radius + SB.radius;
  double d0[3], dv[3];
  for (int d = 0; d < 3; ++d) {
    d0[d] = SB.x[d] - SA.x[d];
    dv[d] = h * (MB.v[d] - MA.v[d]);
  }
  const auto firstWithin = [&](double distance) {  // 2: never within it in the step
    const double c = dot(d0, d0) - distance * distance;
    if (c <= 0.0) return 0.0;
    const double a = dot(dv, dv), b = dot(d0, dv), disc = b * b - a * c;
    if (!(a > 0.0) || b >= 0.0 || disc < 0.0) return 2.0;  // not closing in, or passing by
    const double s = (-b - std::sqrt(disc)) / a;
    return s <= 1.0 ? s : 2.0;
  };
  const double near = firstWithin((1.0 + kMargin) * R);
  if (near > 1.0) return;
  const double touch = firstWithin((1.0 + kSlop) * R);
  const double s = touch <= 1.0 ? touch : near;  // the normal: where they touch, or near
  Found& f = out.emplace_back();                 // every field set here, in place
  Contact& ct = f.c;
  ct.lambdaN = ct.lambdaT[0] = ct.lambdaT[1] = ct.lambdaT[2] = 0.0;
  f.info.plane = 0.0;
  f.info.surface = 0;
  ct.i = static_cast<std::uint32_t>(ka);
  ct.j = static_cast<std::uint32_t>(kb);
  double p[3], len2 = 0.0;
  for (int d = 0; d < 3; ++d) {
    p[d] = d0[d] + s * dv[d];
    len2 += p[d] * p[d];
  }
  const double len = std::sqrt(len2);
  for (int d = 0; d < 3; ++d) ct.n[d] = len > 0.0 ? p[d] / len : (d == 1 ? 1.0 : 0.0);
  ct.gap = dot(ct.n, d0) - R;
  f.info.toi = touch;
  f.info.e = params_.restitution;
  const std::uint64_t ia = ids_[A.particle], ib = ids_[B.particle];
  f.info.keyA = std::min(ia, ib);
  f.info.keyB = std::max(ia, ib);
  f.info.low = ib <= ia ? B.particle : A.particle;
}

void ParticleContacts::findStatic(std::size_t k, std::size_t s, double h,
                                  std::vector<Found>& out) const {
  const Body& B = bodies_[k];
  const Shape& S = shape_[k];
  const Motion& M = motion_[k];
  if (M.invMass == 0.0) return;
  const Collider& col = *statics_[s].collider;
  const double slop = kSlop * 2.0 * S.radius, margin = kMargin * 2.0 * S.radius;
  const PlaneCollider* plane = runDetection_ ? planes_[s] : nullptr;  // fast: planes inline
  const double d0 = (plane ? fast::planeDistance(*plane, S.x) : col.distance(S.x)) - S.radius;
  const double step[3] = {h * M.v[0], h * M.v[1], h * M.v[2]};
  const double L = std::sqrt(dot(step, step));
  if (d0 - L > margin) return;  // too far to come near it in the step
  // Conservative advancement (the distance is 1-Lipschitz): step along the path by the
  // distance to the surface until within the margin of it; none if not in the step.
  double t = 0.0, dist = d0, p[3] = {S.x[0], S.x[1], S.x[2]};
  for (int it = 0; it < 64 && dist > margin; ++it) {
    t += (dist - 0.5 * margin) / L;
    if (t > 1.0) return;
    for (int d = 0; d < 3; ++d) p[d] = S.x[d] + t * step[d];
    dist = col.distance(p) - S.radius;
  }
  if (dist > margin) return;
  // One contact per surface near there (a container's corner has three), each on the
  // surface's tangent plane n·x = plane: gap(t') = gap0 + t'·(n·step) along the step.
  SurfacePoint near[Collider::kMaxSurfaces];
  const int count = col.surfacesNear(p, S.radius + margin, near);
  for (int q = 0; q < count; ++q) {
    Found& f = out.emplace_back();  // every field set here, in place
    Contact& ct = f.c;
    ct.lambdaN = ct.lambdaT[0] = ct.lambdaT[1] = ct.lambdaT[2] = 0.0;
    ct.i = kStatic + static_cast<std::uint32_t>(s);
    ct.j = static_cast<std::uint32_t>(k);
    f.info.surface = static_cast<std::uint8_t>(near[q].id);
    for (int d = 0; d < 3; ++d) ct.n[d] = near[q].normal[d];
    const double rate = dot(step, ct.n);
    ct.gap = near[q].distance - S.radius - t * rate;
    f.info.plane = dot(ct.n, p) - near[q].distance;
    f.info.toi = ct.gap <= slop                        ? 0.0
                 : rate < 0.0 && ct.gap + rate <= slop ? (slop - ct.gap) / rate
                                                       : 2.0;
    f.info.e = statics_[s].surface.restitution;
    f.info.keyA = ids_[B.particle];
    f.info.low = B.particle;
    f.info.keyB =
        ParticleState::kColliderKey - (Collider::kMaxSurfaceIds * static_cast<std::uint64_t>(s) +
                                       static_cast<std::uint64_t>(near[q].id));
  }
}

// Last step's impulses for this step's contacts: the stored list is sorted by (a, b) and the
// particles by id, so one merge finds each particle's run of stored impulses.
void ParticleContacts::findRuns(const ParticleSystem& ps) {
  if (fastPhases()) return findRunsInParallel(ps);
  const auto& stored = ps.contactImpulses;
  const std::size_t n = ps.count();
  runStart_.resize(n);
  runEnd_.resize(n);
  std::size_t q = 0;
  for (std::size_t i = 0; i < n; ++i) {
    while (q < stored.size() && stored[q].a < ps.id[i]) ++q;
    runStart_[i] = static_cast<std::uint32_t>(q);
    while (q < stored.size() && stored[q].a == ps.id[i]) ++q;
    runEnd_[i] = static_cast<std::uint32_t>(q);
  }
}

void ParticleContacts::warmStart(const std::vector<ParticleState::ContactImpulse>& stored,
                                 std::vector<Found>& found) const {
  for (Found& f : found) {
    Contact& ct = f.c;
    ct.lambdaN = 0.0;
    ct.lambdaT[0] = ct.lambdaT[1] = ct.lambdaT[2] = 0.0;
    const std::uint32_t pa = f.info.low;
    for (std::uint32_t r = runStart_[pa]; r < runEnd_[pa]; ++r) {
      if (stored[r].b != f.info.keyB) continue;
      // The old impulse on the new normal: its normal part, and its friction projected onto
      // the new tangent plane and kept in the friction cone.
      ct.lambdaN = stored[r].normal;
      const double tn = dot(stored[r].tangent, ct.n);
      double t2 = 0.0;
      for (int d = 0; d < 3; ++d) {
        ct.lambdaT[d] = stored[r].tangent[d] - tn * ct.n[d];
        t2 += ct.lambdaT[d] * ct.lambdaT[d];
      }
      const double limit = friction(ct) * ct.lambdaN;
      if (t2 > limit * limit) {
        const double scale = limit / std::sqrt(t2);
        for (double& l : ct.lambdaT) l *= scale;
      }
      break;
    }
  }
}

// Greedy colouring in detection order (each contact gets the lowest colour none of its
// particles' contacts has yet). Then the sweeps' order: tiles of consecutive detection chunks
// (bodies near in the grid order, so a tile's bodies stay in cache while the sweep is in it),
// each tile's contacts in colour order. Two tiles of one parity share no body, so the even
// tiles run in parallel, then the odd ones: the same bits on any thread count.
void ParticleContacts::colour() {
  const bool inChunks = fastPhases();
  if (inChunks)
    colourInChunks();
  else
    colourInOrder();
  const std::size_t tileChunks = chooseTiles();
  const std::size_t tiles = (chunkContacts_.size() + tileChunks - 1) / tileChunks;
  if (inChunks)
    sortInChunks(tileChunks, tiles);
  else
    sortInOrder(tileChunks, tiles);
  // Either way keyStart_[t·(kColours + 1) + k] is now the end of tile t's contacts of colour k
  // in contacts_ (the counting sort leaves it so), and tileStart_ holds the tiles' starts.
}

// colour()'s first pass, in detection order: each contact's colour (colours_), each chunk's
// span of bodies, which bodies have a contact, and each collider's count.
void ParticleContacts::colourInOrder() {
  std::size_t m = 0;
  for (const auto& chunk : chunkContacts_) m += chunk.size();
  colourMask_.assign(bodies_.size(), 0);
  inContact_.assign(bodies_.size(), 0);
  staticCounts_.assign(statics_.size(), 0);
  colours_.resize(m);
  // Per chunk, the lowest and highest body its contacts touch (chooseTiles()).
  const std::size_t chunks = chunkContacts_.size();
  chunkLo_.assign(chunks, ~std::uint32_t{0});
  chunkHi_.assign(chunks, 0);
  std::size_t c = 0;
  for (std::size_t chunk = 0; chunk < chunks; ++chunk)
    for (const Found& f : chunkContacts_[chunk]) {
      const Contact& ct = f.c;
      const bool pair = !isStatic(ct.i);
      chunkLo_[chunk] = std::min(chunkLo_[chunk], pair ? std::min(ct.i, ct.j) : ct.j);
      chunkHi_[chunk] = std::max(chunkHi_[chunk], std::max(pair ? ct.i : 0, ct.j));
      colours_[c++] = static_cast<std::uint8_t>(takeColour(ct.i, ct.j));
      inContact_[ct.j] = 1;
      if (pair)
        inContact_[ct.i] = 1;
      else
        ++staticCounts_[ct.i - kStatic];
    }
}

// colour()'s counting sort by (tile, colour), in detection order: contacts_, info_, ends_.
void ParticleContacts::sortInOrder(std::size_t tileChunks, std::size_t tiles) {
  const std::size_t m = colours_.size();
  constexpr std::size_t kKeys = kColours + 1;
  std::vector<std::size_t>& start = keyStart_;  // the counting sort by (tile, colour)
  start.assign(tiles * kKeys + 1, 0);
  std::size_t c = 0;
  for (std::size_t chunk = 0; chunk < chunkContacts_.size(); ++chunk)
    for (std::size_t q = 0; q < chunkContacts_[chunk].size(); ++q)
      ++start[(chunk / tileChunks) * kKeys + colours_[c++] + 1];
  for (std::size_t k = 0; k + 1 < start.size(); ++k) start[k + 1] += start[k];
  tileStart_.resize(tiles + 1);
  for (std::size_t t = 0; t <= tiles; ++t) tileStart_[t] = start[t * kKeys];
  contacts_.resize(m);
  info_.resize(m);
  ends_.resize(m);
  c = 0;
  for (std::size_t chunk = 0; chunk < chunkContacts_.size(); ++chunk)
    for (const Found& f : chunkContacts_[chunk]) {
      const std::size_t q = start[(chunk / tileChunks) * kKeys + colours_[c++]]++;
      contacts_[q] = f.c;
      info_[q] = f.info;
      ends_[q] = {f.c.i, f.c.j};
    }
}

// The fewest detection chunks per tile (kTileChunks, doubled as needed) for which tiles t and
// t + 2 share no body: each tile's bodies span [lo_t, hi_t], and hi_t < lo_(t+2) for every t
// makes all tiles of one parity disjoint (lo_t <= hi_t). At worst one tile: all in order.
// Each chunk's [lo, hi] (chunkLo_, chunkHi_) is found by colour()'s pass over the contacts.
std::size_t ParticleContacts::chooseTiles() {
  const std::size_t chunks = chunkContacts_.size();
  std::size_t size = kTileChunks;
  for (; size < chunks; size *= 2) {
    const std::size_t tiles = (chunks + size - 1) / size;
    const auto span = [&](std::size_t t, bool high) {  // the tile's highest or lowest body
      std::uint32_t r = high ? 0 : ~std::uint32_t{0};
      for (std::size_t chunk = t * size; chunk < std::min(chunks, (t + 1) * size); ++chunk)
        r = high ? std::max(r, chunkHi_[chunk]) : std::min(r, chunkLo_[chunk]);
      return r;
    };
    bool disjoint = true;
    for (std::size_t t = 0; t + 2 < tiles && disjoint; ++t)
      disjoint = span(t, true) < span(t + 2, false);
    if (disjoint) break;
  }
  return std::max<std::size_t>(1, std::min(size, chunks));
}

template <class Fn>
long long ParticleContacts::eachColour(Fn&& fn) {
  long long changed = 0;
  const std::size_t tiles = tileStart_.size() - 1;
  for (std::size_t parity = 0; parity < 2; ++parity)
    changed += parallel::sumCounts<long long>(
        (tiles + 1 - parity) / 2, 1, [&](std::size_t tb, std::size_t te) {
          long long count = 0;
          for (std::size_t t = 2 * tb + parity; t < 2 * te + parity; t += 2)
            for (std::size_t q = tileStart_[t]; q < tileStart_[t + 1]; ++q) count += fn(q);
          return count;
        });
  return changed;
}

template <class Fn>
long long ParticleContacts::eachRun(Fn&& fn) {
  constexpr std::size_t kKeys = kColours + 1;
  const std::size_t tiles = tileStart_.size() - 1;
  long long changed = 0;
  for (std::size_t parity = 0; parity < 2; ++parity)
    changed += parallel::sumCounts<long long>(
        (tiles + 1 - parity) / 2, 1, [&](std::size_t tb, std::size_t te) {
          long long count = 0;
          for (std::size_t t = 2 * tb + parity; t < 2 * te + parity; t += 2)
            for (std::size_t k = 0; k < kKeys; ++k) {
              const std::size_t key = t * kKeys + k;
              const std::size_t b = key == 0 ? 0 : keyStart_[key - 1], e = keyStart_[key];
              if (b < e) count += fn(b, e, k < kColours);
            }
          return count;
        });
  return changed;
}

bool ParticleContacts::simdSweeps() const {
  return fast::enabled() && fast::contactSweepsAvailable();
}

fast::SweepBodies ParticleContacts::sweepBodies() {
  static_assert(sizeof(ContactInfo) % sizeof(double) == 0);
  return {motion_.data(),
          shape_.data(),
          kStatic,
          staticFriction_.data(),
          params_.friction,
          info_.empty() ? nullptr : &info_[0].plane,
          sizeof(ContactInfo) / sizeof(double),
          kOverlap,
          kCoincident};
}

void ParticleContacts::applyImpulse(const Contact& c, const double* p) {
  Motion& J = motion_[c.j];
  for (int d = 0; d < 3; ++d) J.v[d] += J.invMass * p[d];
  if (isStatic(c.i)) return;
  Motion& I = motion_[c.i];
  for (int d = 0; d < 3; ++d) I.v[d] -= I.invMass * p[d];
}

double ParticleContacts::massN(const Contact& c) const {
  const double wj = motion_[c.j].invMass;
  return 1.0 / (isStatic(c.i) ? wj : motion_[c.i].invMass + wj);
}

double ParticleContacts::friction(const Contact& c) const {
  return isStatic(c.i) ? statics_[c.i - kStatic].surface.friction : params_.friction;
}

// The relative velocity v_j − v_i of a contact (the surface does not move).
namespace {
template <class M>
void relativeVelocity(const M* I, const M& J, double* u) {
  for (int d = 0; d < 3; ++d) u[d] = J.v[d] - (I ? I->v[d] : 0.0);
}
}  // namespace

// --- 2. collision pass: restitution -------------------------------------------------------

bool ParticleContacts::collide(std::size_t q, double h, double restSpeed) {
  const Contact& c = contacts_[q];
  const ContactInfo& info = info_[q];
  const Motion* MI = isStatic(c.i) ? nullptr : &motion_[c.i];
  double u[3];
  relativeVelocity(MI, motion_[c.j], u);
  const double un = dot(u, c.n);
  // Not touching in the step, separating, or too slow to bounce.
  if (info.toi > 1.0 || un >= 0.0 || -info.e * un < restSpeed) return false;
  // Normal impulse P_n = −(1 + e) u_n m (m = 1/(w_i + w_j)); friction: the impulse that
  // stops the tangential sliding, within the Coulomb cone |P_t| <= μ P_n.
  const double m = massN(c);
  const double pn = -(1.0 + info.e) * un * m;
  double ut[3];
  for (int d = 0; d < 3; ++d) ut[d] = u[d] - un * c.n[d];
  const double utLen = std::sqrt(dot(ut, ut));
  const double stick = utLen * m, pt = std::min(stick, friction(c) * pn);
  double p[3];
  for (int d = 0; d < 3; ++d) p[d] = pn * c.n[d] - (utLen > 0.0 ? pt / utLen : 0.0) * ut[d];
  applyImpulse(c, p);
  // The impulse acts from the time of impact on: x = x0 + h v + shift, shift = −t·h·Δv. Its
  // time t is the contact's time of impact, or later: the time the velocity that made it
  // arrived (a row of touching balls passes an impulse on at the moment it was struck).
  Body& J = bodies_[c.j];
  Body* I = MI ? &bodies_[c.i] : nullptr;
  const double t = std::max({info.toi, J.tau, I ? I->tau : 0.0});
  for (int d = 0; d < 3; ++d) J.shift[d] -= t * h * motion_[c.j].invMass * p[d];
  J.tau = t;
  if (I) {
    for (int d = 0; d < 3; ++d) I->shift[d] += t * h * MI->invMass * p[d];
    I->tau = t;
  }
  return true;
}

// Sweeps of impacts until one applies none: a colour's runs four contacts at a time where
// simdSweeps() (the same bits), as solveAll.
void ParticleContacts::collisionPass(double h, double restSpeed) {
  static_assert(sizeof(ContactInfo) % sizeof(double) == 0 && sizeof(Body) % sizeof(double) == 0);
  const bool simd = simdSweeps();
  const fast::SweepBodies w = sweepBodies();
  const fast::ImpactRecords m{
      info_.empty() ? nullptr : &info_[0].toi,     info_.empty() ? nullptr : &info_[0].e,
      sizeof(ContactInfo) / sizeof(double),        bodies_.empty() ? nullptr : bodies_[0].shift,
      bodies_.empty() ? nullptr : &bodies_[0].tau, sizeof(Body) / sizeof(double)};
  for (int sweep = 0; sweep < params_.iterations; ++sweep)
    if (eachRun([&](std::size_t b, std::size_t e, bool coloured) {
          long long hits = 0;
          if (simd && coloured)
            b = fast::collideAvx2(contacts_.data(), b, e, w, m, h, restSpeed, hits);
          for (std::size_t q = b; q < e; ++q) hits += collide(q, h, restSpeed);
          return hits;
        }) == 0)
      return;
}

// --- 3. contact pass: e = 0, warm-started sequential impulses ------------------------------

void ParticleContacts::solveContact(Contact& c, double h) {
  const Motion* I = isStatic(c.i) ? nullptr : &motion_[c.i];
  double u[3];
  relativeVelocity(I, motion_[c.j], u);
  // Normal: u_n >= −max(gap, 0)/h (it may close its gap in the step, no more), λ_n >= 0.
  const double target = -std::max(c.gap, 0.0) / h;
  const double un = dot(u, c.n);
  // No impulse yet and not closing faster than allowed: it stays at none (λ_n = 0 leaves no
  // friction either), as the full update below would find.
  if (c.lambdaN == 0.0 && un >= target) return;
  const double m = massN(c);
  const double lambda = std::max(0.0, c.lambdaN + m * (target - un));
  const double dn = lambda - c.lambdaN;
  c.lambdaN = lambda;
  double p[3];
  for (int d = 0; d < 3; ++d) {
    p[d] = dn * c.n[d];
    u[d] += dn / m * c.n[d];  // the relative velocity after it
  }
  // Friction: stop the sliding, the accumulated impulse within |λ_t| <= μ λ_n.
  const double un2 = dot(u, c.n);
  double lt[3], lt2 = 0.0;
  for (int d = 0; d < 3; ++d) {
    lt[d] = c.lambdaT[d] - m * (u[d] - un2 * c.n[d]);
    lt2 += lt[d] * lt[d];
  }
  const double limit = friction(c) * c.lambdaN;
  if (lt2 > limit * limit) {
    const double scale = limit / std::sqrt(lt2);
    for (double& l : lt) l *= scale;
  }
  for (int d = 0; d < 3; ++d) {
    p[d] += lt[d] - c.lambdaT[d];
    c.lambdaT[d] = lt[d];
  }
  applyImpulse(c, p);
}

void ParticleContacts::applyWarmStart(Contact& c) {
  const double* si = isStatic(c.i) ? nullptr : bodies_[c.i].shift;
  const double* sj = bodies_[c.j].shift;
  for (int d = 0; d < 3; ++d) c.gap += c.n[d] * (sj[d] - (si ? si[d] : 0.0));
  double p[3];
  for (int d = 0; d < 3; ++d) p[d] = c.lambdaN * c.n[d] + c.lambdaT[d];
  applyImpulse(c, p);
}

void ParticleContacts::contactPass(double h) {
  // The gaps after the impacts' position corrections; then last step's impulses (warm start):
  // a colour's runs four contacts at a time where simdSweeps(), as solveAll.
  static_assert(sizeof(Body) % sizeof(double) == 0 && offsetof(Body, shift) == 0);
  const bool simd = simdSweeps();
  const fast::SweepBodies w = sweepBodies();
  eachRun([&](std::size_t b, std::size_t e, bool coloured) {
    if (simd && coloured)
      b = fast::warmStartAvx2(contacts_.data(), b, e, w, bodies_.data()->shift,
                              sizeof(Body) / sizeof(double));
    for (std::size_t q = b; q < e; ++q) applyWarmStart(contacts_[q]);
    return 0LL;
  });
  for (int it = 0; it < params_.iterations; ++it) solveAll(h);
  eachLevel([&](std::size_t q) { return shock(q, h); });
}

// One sweep of sequential impulses: a colour's runs four contacts at a time in the AVX2 lanes
// where simdSweeps() (the same bits), their remainders and the leftover colour one at a time.
void ParticleContacts::solveAll(double h) {
  const bool simd = simdSweeps();
  const fast::SweepBodies w = sweepBodies();
  eachRun([&](std::size_t b, std::size_t e, bool coloured) {
    if (simd && coloured) b = fast::solveContactsAvx2(contacts_.data(), b, e, w, h);
    for (std::size_t q = b; q < e; ++q) solveContact(contacts_[q], h);
    return 0LL;
  });
}

// Shock propagation (GBF §5.2): level by level up from the colliders, each contact still
// closing faster than its gap allows gets the normal impulse that stops it, applied to its
// upper particle alone (the lower one as if of infinite mass). A stack the iterations left
// not quite converged is then at rest at once. The accumulated impulses (the next step's warm
// start) are left as the iterations found them.
bool ParticleContacts::shock(std::size_t q, double h) {
  const Contact& c = contacts_[q];
  const std::uint8_t frozen = frozen_[q];
  if (!isStatic(c.i) && frozen == 0) return false;  // a pair of one level: done already
  Motion& J = motion_[c.j];
  Motion* I = isStatic(c.i) ? nullptr : &motion_[c.i];
  double u[3];
  relativeVelocity(I, J, u);
  const double deficit = -std::max(c.gap, 0.0) / h - dot(u, c.n);
  if (!(deficit > 0.0)) return false;
  const bool jMoves = !I || frozen == 1;
  Motion& upper = jMoves ? J : *I;
  for (int d = 0; d < 3; ++d) upper.v[d] += (jMoves ? deficit : -deficit) * c.n[d];
  return true;
}

// --- 4. positions --------------------------------------------------------------------------

// The level schedule of the shock propagation. Levels by breadth-first
// search over the contact graph from the particles touching a collider (level 0); a pair of
// different levels has its lower particle `frozen` for the shock propagation. Groups in level
// order — group L holds the contacts whose upper particle has level L — then the contacts of
// particles not connected to any collider; within a group the contacts are coloured by their
// particles, so each colour of a group runs in parallel. A pair of one level (or of none) is
// coloured but left out of the order: shock() does nothing there. The passes read the
// contacts' bodies from ends_ (8 bytes a contact), not from the 72-byte records.
void ParticleContacts::scheduleLevels() {
  if (fastPhases()) return scheduleLevelsInParallel();
  constexpr std::uint32_t kNone = ~std::uint32_t{0};
  const std::size_t nb = bodies_.size(), m = contacts_.size();
  adjStart_.assign(nb + 1, 0);
  for (const auto& [i, j] : ends_)
    if (!isStatic(i)) {
      ++adjStart_[i + 1];
      ++adjStart_[j + 1];
    }
  for (std::size_t k = 0; k < nb; ++k) adjStart_[k + 1] += adjStart_[k];
  // One pass fills the adjacency (a pair) and seeds the search (a collider's particle).
  adj_.resize(adjStart_[nb]);
  adjFill_.assign(adjStart_.begin(), adjStart_.end() - 1);
  level_.assign(nb, kNone);
  queue_.clear();
  for (const auto& [i, j] : ends_)
    if (!isStatic(i)) {
      adj_[adjFill_[i]++] = j;
      adj_[adjFill_[j]++] = i;
    } else if (level_[j] == kNone) {
      level_[j] = 0;
      queue_.push_back(j);
    }
  for (std::size_t q = 0; q < queue_.size(); ++q)
    for (std::uint32_t a = adjStart_[queue_[q]]; a < adjStart_[queue_[q] + 1]; ++a)
      if (level_[adj_[a]] == kNone) {
        level_[adj_[a]] = level_[queue_[q]] + 1;
        queue_.push_back(adj_[a]);
      }
  // Each contact's group (its upper particle's level; unconnected last) and frozen side.
  // The breadth-first search gives levels in queue order: the last one is the highest.
  const std::uint32_t levels = queue_.empty() ? 0 : level_[queue_.back()] + 1;
  projGroup_.resize(m);
  frozen_.resize(m);
  std::vector<std::size_t>& groupStart = groupStart_;
  groupStart.assign(static_cast<std::size_t>(levels) + 2, 0);
  for (std::size_t k = 0; k < m; ++k) ++groupStart[classify(k, levels) + 1];
  for (std::size_t g = 0; g + 1 < groupStart.size(); ++g) groupStart[g + 1] += groupStart[g];
  // By group: the contact, and its bodies beside it (the colouring reads them in this order).
  std::vector<std::uint32_t>& byGroup = byGroup_;
  byGroup.resize(m);
  groupEnds_.resize(m);
  nextGroup_.assign(groupStart.begin(), groupStart.end() - 1);
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t at = nextGroup_[projGroup_[k] & kGroupMask]++;
    byGroup[at] = static_cast<std::uint32_t>(k);
    groupEnds_[at] = ends_[k];
  }
  // Colour each group; its particles' masks are cleared after it.
  colourMask_.assign(nb, 0);
  projOrder_.resize(m);
  projRanges_.clear();
  std::size_t out = 0;
  for (std::size_t g = 0; g + 1 < groupStart.size(); ++g) {
    const std::size_t b = groupStart[g], e = groupStart[g + 1];
    std::size_t counts[kColours + 1] = {};
    for (std::size_t q = b; q < e; ++q) {
      const int k = takeColour(groupEnds_[q][0], groupEnds_[q][1]);
      colours_[q] = static_cast<std::uint8_t>(k);  // reused: indexed by schedule position
      counts[k] += projGroup_[byGroup[q]] >> 31;
    }
    std::size_t next[kColours + 1];
    for (int k = 0; k <= kColours; ++k) {
      next[k] = out;
      if (counts[k] > 0) projRanges_.push_back({out, out + counts[k], k < kColours});
      out += counts[k];
    }
    for (std::size_t q = b; q < e; ++q) {
      const auto [i, j] = groupEnds_[q];
      if (projGroup_[byGroup[q]] >> 31) projOrder_[next[colours_[q]]++] = byGroup[q];
      colourMask_[j] = 0;
      if (!isStatic(i)) colourMask_[i] = 0;
    }
  }
  projOrder_.resize(out);
}

std::uint32_t ParticleContacts::classify(std::size_t k, std::uint32_t levels) {
  constexpr std::uint32_t kNone = ~std::uint32_t{0};
  const auto [i, j] = ends_[k];
  const bool pair = !isStatic(i);
  const std::uint32_t lj = level_[j], li = pair ? level_[i] : lj;
  const std::uint8_t frozen = pair && li != lj ? (li < lj ? 1 : 2) : 0;
  frozen_[k] = frozen;
  // The shock acts at collider contacts and at pairs of two levels (kept: bit 31).
  const std::uint32_t group = lj == kNone ? levels : std::max(li, lj);
  projGroup_[k] = group | (!pair || frozen != 0 ? std::uint32_t{1} << 31 : 0);
  return group;
}

bool ParticleContacts::project(std::size_t q) {
  const Contact& c = contacts_[q];
  Shape& J = shape_[c.j];
  if (isStatic(c.i)) {  // off the surface's tangent plane n·x = plane
    const double C = dot(c.n, J.x) - info_[q].plane - J.radius;
    if (C >= -kOverlap * 2.0 * J.radius) return false;
    for (int d = 0; d < 3; ++d) J.x[d] -= C * c.n[d];
    return true;
  }
  // Two spheres: move them apart along the line of centres, in inverse proportion to their
  // masses, until they touch (C = |x_j − x_i| − R = 0; position-based, Müller et al. 2007).
  Shape& I = shape_[c.i];
  double d[3];
  for (int a = 0; a < 3; ++a) d[a] = J.x[a] - I.x[a];
  const double R = I.radius + J.radius, len2 = dot(d, d), least = (1.0 - kOverlap) * R;
  if (len2 >= least * least) return false;  // apart, or overlapping by less than kOverlap·R
  const double len = std::sqrt(len2), C = len - R;
  const double* dir = c.n;
  double unit[3];
  if (len > kCoincident * R) {
    for (int a = 0; a < 3; ++a) unit[a] = d[a] / len;
    dir = unit;
  }
  const double move = -C * massN(c);
  for (int a = 0; a < 3; ++a) {
    J.x[a] += move * motion_[c.j].invMass * dir[a];
    I.x[a] -= move * motion_[c.i].invMass * dir[a];
  }
  return true;
}

template <class Fn>
long long ParticleContacts::eachLevel(Fn&& fn) {
  long long changed = 0;
  for (const Range& r : projRanges_)
    changed += parallel::sumCounts<long long>(
        r.end - r.begin, r.parallel ? kGrainContacts : r.end - r.begin + 1,
        [&](std::size_t b, std::size_t e) {
          long long count = 0;
          for (std::size_t q = r.begin + b; q < r.begin + e; ++q) count += fn(projOrder_[q]);
          return count;
        });
  return changed;
}

// The projection sweeps, as solveAll: four contacts at a time where simdSweeps().
void ParticleContacts::projectAll() {
  const bool simd = simdSweeps();
  const fast::SweepBodies w = sweepBodies();
  if (simd) {  // what the AVX2 projection reads of each contact, in 40 bytes
    projectRows_.resize(contacts_.size());
    parallel::forRange(contacts_.size(), kGrainContacts, [&](std::size_t b, std::size_t e) {
      fast::fillProjectRows(contacts_.data(), b, e, w, projectRows_.data());
    });
  }
  for (int it = 0; it < params_.iterations; ++it)
    if (eachRun([&](std::size_t b, std::size_t e, bool coloured) {
          long long moved = 0;
          if (simd && coloured) b = fast::projectContactsAvx2(projectRows_.data(), b, e, w, moved);
          for (std::size_t q = b; q < e; ++q) moved += project(q);
          return moved;
        }) == 0)
      return;
}

void ParticleContacts::positionPass(double h) {
  parallel::forRange(bodies_.size(), parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) {
      if (!inContact_[k]) continue;
      const Body& B = bodies_[k];
      for (int d = 0; d < 3; ++d) shape_[k].x[d] += h * motion_[k].v[d] + B.shift[d];
    }
  });
  projectAll();
}

void ParticleContacts::scatter(ParticleSystem& ps) const {
  parallel::forRange(bodies_.size(), parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) {
      if (!inContact_[k]) continue;  // no contact: the integrator's step stands
      const std::uint32_t p = bodies_[k].particle;
      for (int d = 0; d < 3; ++d) {
        ps.x[3 * p + d] = shape_[k].x[d];
        ps.v[3 * p + d] = motion_[k].v[d];
      }
    }
  });
}

void ParticleContacts::storeImpulse(std::size_t q, ParticleState::ContactImpulse& r) const {
  const Contact& c = contacts_[q];
  r.a = info_[q].keyA;
  r.b = info_[q].keyB;
  r.normal = c.lambdaN;
  for (int d = 0; d < 3; ++d) r.tangent[d] = c.lambdaT[d];
}

// This step's impulses for the next: sorted by (a, b) — by the particle of id a (particles
// are in id order) with a counting sort, then each particle's few by b.
void ParticleContacts::storeImpulses(ParticleSystem& ps) {
  if (fastPhases()) return storeImpulsesInParallel(ps);
  const std::size_t n = ps.count();
  storeCount_.assign(n + 1, 0);
  for (std::size_t q = 0; q < contacts_.size(); ++q)
    if (contacts_[q].lambdaN > 0.0) ++storeCount_[info_[q].low + 1];
  for (std::size_t i = 0; i < n; ++i) storeCount_[i + 1] += storeCount_[i];
  auto& out = ps.contactImpulses;
  out.resize(storeCount_[n]);
  for (std::size_t q = 0; q < contacts_.size(); ++q)
    if (contacts_[q].lambdaN > 0.0) storeImpulse(q, out[storeCount_[info_[q].low]++]);
  // storeCount_[i] is now the end of particle i's run, which starts at storeCount_[i − 1].
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t b = i == 0 ? 0 : storeCount_[i - 1], e = storeCount_[i];
    if (e - b > 1) sortByB(out, b, e);
  }
}

// One particle's run out[b, e) sorted by b: a few by insertion, a longer run by std::sort.
// Within a run the keys b are distinct (a contact's key (a, b) is unique), so both give the
// one sorted order.
void ParticleContacts::sortByB(std::vector<ParticleState::ContactImpulse>& out, std::size_t b,
                               std::size_t e) {
  constexpr std::size_t kInsertion = 16;
  if (e - b > kInsertion) {
    std::sort(out.begin() + static_cast<std::ptrdiff_t>(b),
              out.begin() + static_cast<std::ptrdiff_t>(e),
              [](const auto& x, const auto& y) { return x.b < y.b; });
    return;
  }
  for (std::size_t k = b + 1; k < e; ++k) {
    if (!(out[k].b < out[k - 1].b)) continue;  // already in place
    const ParticleState::ContactImpulse r = out[k];
    std::size_t at = k;
    for (; at > b && r.b < out[at - 1].b; --at) out[at] = out[at - 1];
    out[at] = r;
  }
}

namespace {
// FNV-1a over the bytes of n values at p, continued from h.
template <class T>
std::uint64_t hashBytes(std::uint64_t h, const T* p, std::size_t n) {
  const auto* b = reinterpret_cast<const unsigned char*>(p);
  for (std::size_t k = 0; k < n * sizeof(T); ++k) h = (h ^ b[k]) * 0x100000001b3ull;
  return h;
}
template <class T>
std::uint64_t hashAll(std::uint64_t h, const std::vector<T>& v) {
  return hashBytes(hashBytes(h, &v, 0) ^ v.size(), v.data(), v.size());
}
}  // namespace

std::uint64_t ParticleContacts::phaseDigest() const {
  std::uint64_t h = 0xcbf29ce484222325ull;
  h = hashAll(h, contacts_);            // 72 bytes, no padding
  for (const ContactInfo& c : info_) {  // field by field: the record has padding
    h = hashBytes(h, &c.toi, 3);
    h = hashBytes(h, &c.keyA, 2);
    h = hashBytes(h, &c.low, 1);
    h = hashBytes(h, &c.surface, 1);
  }
  h = hashAll(hashAll(hashAll(h, ends_), colours_), tileStart_);
  h = hashAll(hashAll(hashAll(h, keyStart_), level_), projOrder_);
  for (const Range& r : projRanges_) h = hashBytes(hashBytes(h, &r.begin, 2), &r.parallel, 1);
  h = hashAll(hashAll(hashAll(h, frozen_), projGroup_), byGroup_);
  h = hashAll(hashAll(hashAll(h, groupEnds_), groupStart_), inContact_);
  return hashAll(hashAll(hashAll(h, staticCounts_), runStart_), runEnd_);
}

}  // namespace partsim
