// resting_contact.cpp — the resting-contact loops of resting_contact.h. Each step names the
// reference statement it computes (particle_system.cpp: applyContactForces, applyFriction;
// collider.cpp: PlaneCollider::collideEach, respond, addRestingContact), inlined, for one
// surface per particle.
#include "sim/fast/resting_contact.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "core/multiversion.h"
#include "solvers/cg_reductions.h"

namespace partsim::fast {
namespace {

using Contact = ParticleState::Contact;
using detail::contactForce;

struct PlaneLoop {
  double p[3], n[3];
  ContactParams params;
  double restSpeed, stick2;
  float normalF[3], frictionF;
};

// respond() for one particle on the plane (velocity vi; its sticking flag, resting flag and
// contact to set), one surface per particle: the reference's kernels, with addRestingContact
// for one surface inlined.
[[gnu::always_inline]] inline void respondOnPlane(const PlaneLoop& c, double* vi,
                                                  std::uint8_t sticking, std::uint8_t& resting,
                                                  Contact& out) {
  double vn, vt[3];
  if (!contact::responseVelocity(vi, c.n, c.params, c.restSpeed, vn, vt)) return;
  resting = 1;
  out.normal[0] = c.normalF[0], out.normal[1] = c.normalF[1];
  out.normal[2] = c.normalF[2];
  out.friction = c.frictionF;
  contact::stopIfStuck(vi, c.n, vn, vt, sticking, c.stick2);
}

// The lanes of a sum Σ |v|² as cg::dot forms them: element j of the block into lane j mod
// kLanes, in order. Kept in the pass's own locals (no pointer to them escapes), so that they
// stay in registers.
using Lanes = double[cg::kLanes];

// The next n velocity components into lanes (every call but the last adds a multiple of
// kLanes elements).
[[gnu::always_inline]] inline void addSquares(Lanes& lanes, const double* v, std::size_t n) {
  std::size_t j = 0;
  for (; j + cg::kLanes <= n; j += cg::kLanes)
    for (std::size_t k = 0; k < cg::kLanes; ++k) lanes[k] += v[j + k] * v[j + k];
  for (std::size_t k = 0; k < cg::kLanes; ++k)  // the rest, as dot's tail (constant indices)
    if (j + k < n) lanes[k] += v[j + k] * v[j + k];
}

// A group the pass leaves as it is: its squares into both sums.
[[gnu::always_inline]] inline void addSquaresBoth(Lanes& a, Lanes& b, const double* v,
                                                  std::size_t n) {
  std::size_t j = 0;
  for (; j + cg::kLanes <= n; j += cg::kLanes)
    for (std::size_t k = 0; k < cg::kLanes; ++k) {
      const double sq = v[j + k] * v[j + k];
      a[k] += sq;
      b[k] += sq;
    }
  for (std::size_t k = 0; k < cg::kLanes; ++k) {
    if (j + k >= n) continue;
    const double sq = v[j + k] * v[j + k];
    a[k] += sq;
    b[k] += sq;
  }
}

// The contact power collidePlaneBalanced gathers (PlaneBalance::contactBefore), particle by
// particle in index order as contactPowerWith adds it.
struct PassBalance {
  const ParticleSystem& ps;
  const BlockForces& forces;
  double stick2;
  double contactBefore = 0.0;
  double speed2Before = 0.0, speed2After = 0.0;  // the lanes combined, at the end of the pass

  // Particle i rests since the last pass: its contact force's power at its velocity now (none
  // at v = 0), P = f_contact · v.
  void addContactPower(std::size_t i) {
    const double* vi = &ps.v[3 * i];
    if (vi[0] == 0.0 && vi[1] == 0.0 && vi[2] == 0.0) return;
    double f[3];
    forces.fusedForce(i, f);
    contactBefore += detail::contactPowerOf(ps.contact[i], vi, stick2, f);
  }
};

// collideEach over count particles (the first one particle `first`); with g, also the change
// of World::energy it makes (kinetic energy and gravity's potential, g the sum of the gravity
// forces' accelerations, masses m) added to change; with bal, the contact power of the
// particles resting since the last pass, before their response.
void planeLoop(const PlaneLoop& c, std::size_t count, double* x, double* v, const double* w,
               const std::uint8_t* sticking, std::uint8_t* resting, Contact* contact,
               const double* m, const double* g, double& change, long long& contacts,
               std::size_t& moved, std::size_t first = 0, PassBalance* bal = nullptr) {
  const double n0 = c.n[0], n1 = c.n[1], n2 = c.n[2];
  for (std::size_t i = 0; i < count; ++i) {
    if (bal && resting[i]) bal->addContactPower(first + i);
    resting[i] = 0;
    double* xi = x + 3 * i;
    double* vi = v + 3 * i;
    const double d = (xi[0] - c.p[0]) * n0 + (xi[1] - c.p[1]) * n1 + (xi[2] - c.p[2]) * n2;
    if (d >= kSurfaceEpsilon || w[i] == 0.0) continue;  // clear of the plane, or pinned
    const double x0[3] = {xi[0], xi[1], xi[2]}, v0[3] = {vi[0], vi[1], vi[2]};
    if (d < 0.0) {  // crossed: back onto the surface
      xi[0] -= d * n0;
      xi[1] -= d * n1;
      xi[2] -= d * n2;
      moved += d < -kSurfaceEpsilon;
    }
    ++contacts;
    respondOnPlane(c, vi, sticking[i], resting[i], contact[i]);
    if (!g) continue;
    double kinetic = 0.0, potential = 0.0;
    for (int k = 0; k < 3; ++k) {
      kinetic += vi[k] * vi[k] - v0[k] * v0[k];
      potential += g[k] * (xi[k] - x0[k]);
    }
    change += m[i] * (0.5 * kinetic - potential);
  }
}

}  // namespace

void contactForces(const ParticleSystem& ps, std::size_t begin, std::size_t end, double* f,
                   std::uint8_t* pressed, std::uint8_t* sticking, double* power) {
  const std::uint8_t* resting = ps.resting.data() + begin;
  const Contact* contact = ps.contact.data() + begin;
  const double* v = ps.v.data() + 3 * begin;
  const double stick2 = ps.stickSpeed * ps.stickSpeed;
  if (!power) {
    for (std::size_t i = 0; i < end - begin; ++i)
      if (resting[i])
        contactForce(contact[i], v + 3 * i, stick2, f + 3 * i, pressed[i], sticking[i]);
    return;
  }
  double sum = 0.0;  // contactPowerWith's sum: f_contact = f after the kernel - f before
  for (std::size_t i = 0; i < end - begin; ++i) {
    if (!resting[i]) continue;
    const double* vi = v + 3 * i;
    double* fi = f + 3 * i;
    const double without[3] = {fi[0], fi[1], fi[2]};
    contactForce(contact[i], vi, stick2, fi, pressed[i], sticking[i]);
    if (vi[0] == 0.0 && vi[1] == 0.0 && vi[2] == 0.0) continue;  // at rest: no power
    sum +=
        (fi[0] - without[0]) * vi[0] + (fi[1] - without[1]) * vi[1] + (fi[2] - without[2]) * vi[2];
  }
  *power = sum;
}

double contactPower(const ParticleSystem& ps, std::size_t begin, std::size_t end, const double* f) {
  return contactPowerWith(ps, begin, end, [&](std::size_t i, double* fi) {
    for (std::size_t k = 0; k < 3; ++k) fi[k] = f[3 * (i - begin) + k];
  });
}

namespace {

// stuckOnPlane's test of a group of up to kGroup particles, the cheapest first: the flags,
// v and the contacts compared byte for byte with what a stuck group holds (memcmp), then x.
struct StuckTest {
  static constexpr std::size_t kGroup = 32;
  double p[3], n[3];
  std::uint8_t ones[kGroup];
  double s[3 * kGroup];     // s = 0.0 n for every particle
  Contact contact[kGroup];  // what respond() writes: the plane's normal and friction

  bool group(const ParticleSystem& ps, std::size_t g, std::size_t m) const {
    return std::memcmp(ps.resting.data() + g, ones, m) == 0 &&
           std::memcmp(ps.sticking.data() + g, ones, m) == 0 &&
           std::memcmp(ps.pressed.data() + g, ones, m) == 0 &&
           std::memcmp(ps.v.data() + 3 * g, s, 3 * m * sizeof(double)) == 0 &&
           std::memcmp(ps.contact.data() + g, contact, m * sizeof(Contact)) == 0 &&
           positions(ps.x.data() + 3 * g, ps.invMass.data() + g, m);
  }
  bool positions(const double* x, const double* w, std::size_t m) const {
    constexpr std::uint64_t kMinusZero = 0x8000000000000000u;
    bool all = true;
    for (std::size_t j = 0; j < 3 * m; ++j) all &= std::bit_cast<std::uint64_t>(x[j]) != kMinusZero;
    for (std::size_t i = 0; i < m; ++i) {
      const double* xi = x + 3 * i;
      // The distance as PlaneCollider::distance computes it.
      const double d = (xi[0] - p[0]) * n[0] + (xi[1] - p[1]) * n[1] + (xi[2] - p[2]) * n[2];
      all &= (d >= 0.0) & (d < kSurfaceEpsilon) & (w[i] != 0.0);
    }
    return all;
  }
};

}  // namespace

bool stuckOnPlane(const PlaneCollider& plane, const ParticleSystem& ps, double restSpeed,
                  std::size_t begin, std::size_t end) {
  const float frictionF = static_cast<float>(plane.contactParams().friction);
  if (!(restSpeed > 0.0) || !(frictionF > 0.0f)) return false;
  StuckTest test;
  Contact want{};
  for (std::size_t k = 0; k < 3; ++k) {
    test.n[k] = plane.normal()[k];
    test.p[k] = plane.point()[k];
    want.normal[k] = static_cast<float>(test.n[k]);
  }
  want.friction = frictionF;
  std::fill_n(test.ones, StuckTest::kGroup, std::uint8_t{1});
  std::fill_n(test.contact, StuckTest::kGroup, want);
  for (std::size_t i = 0; i < StuckTest::kGroup; ++i)
    for (std::size_t k = 0; k < 3; ++k) test.s[3 * i + k] = 0.0 * test.n[k];
  // In groups, so that a block in motion fails at its first group.
  for (std::size_t g = begin; g < end; g += StuckTest::kGroup)
    if (!test.group(ps, g, std::min(end, g + StuckTest::kGroup) - g)) return false;
  return true;
}

namespace {

// collidePlane, and with bal the balance's terms (collidePlaneBalanced).
PARTSIM_MULTIVERSION CollideCounts planePass(const PlaneCollider& plane, ParticleSystem& ps,
                                             double restSpeed, std::size_t begin, std::size_t end,
                                             const double* gravity, double* change,
                                             PassBalance* bal) {
  PlaneLoop c{};
  for (int k = 0; k < 3; ++k) {
    c.p[k] = plane.point()[static_cast<std::size_t>(k)];
    c.n[k] = plane.normal()[static_cast<std::size_t>(k)];
    c.normalF[k] = static_cast<float>(c.n[k]);
  }
  c.params = plane.contactParams();
  c.frictionF = static_cast<float>(c.params.friction);
  c.restSpeed = restSpeed;
  c.stick2 = ps.stickSpeed * ps.stickSpeed;
  CollideCounts out;
  double energy = 0.0;
  // As PlaneCollider::collideRange: groups whose distances are all clearly on the legal side
  // are skipped (their resting flags cleared); the others go through the loop whole.
  constexpr std::size_t kGroup = 32;
  double d[kGroup];
  Lanes before = {}, after = {};  // Σ |v|² before and after the pass, with bal
  for (std::size_t g = begin; g < end; g += kGroup) {
    const std::size_t m = std::min(end, g + kGroup) - g;
    const double* q = ps.x.data() + 3 * g;
    for (std::size_t i = 0; i < m; ++i)
      d[i] = (q[3 * i] - c.p[0]) * c.n[0] + (q[3 * i + 1] - c.p[1]) * c.n[1] +
             (q[3 * i + 2] - c.p[2]) * c.n[2];
    // Near: some !(d >= ε) (a NaN distance too), counted as an integer so that it vectorises.
    std::size_t clear = 0;
    for (std::size_t i = 0; i < m; ++i) clear += d[i] >= kSurfaceEpsilon;
    const bool near = clear != m;
    std::uint8_t* resting = ps.resting.data() + g;
    const double* vg = ps.v.data() + 3 * g;
    if (!near) {
      if (bal) {  // v stays; the particles that rested leave the plane
        addSquaresBoth(before, after, vg, 3 * m);
        std::uint8_t rested = 0;
        for (std::size_t i = 0; i < m; ++i) rested |= resting[i];
        for (std::size_t i = 0; rested && i < m; ++i)
          if (resting[i]) bal->addContactPower(g + i);
      }
      std::fill_n(resting, m, std::uint8_t{0});
      continue;
    }
    if (bal) addSquares(before, vg, 3 * m);
    planeLoop(c, m, ps.x.data() + 3 * g, ps.v.data() + 3 * g, ps.invMass.data() + g,
              ps.sticking.data() + g, resting, ps.contact.data() + g, ps.mass.data() + g, gravity,
              energy, out.contacts, out.moved, g, bal);
    if (bal) addSquares(after, vg, 3 * m);
  }
  if (change) *change = energy;
  if (bal) bal->speed2Before = cg::combineLanes(before), bal->speed2After = cg::combineLanes(after);
  return out;
}

}  // namespace

CollideCounts collidePlane(const PlaneCollider& plane, ParticleSystem& ps, double restSpeed,
                           std::size_t begin, std::size_t end, const double* gravity,
                           double* change) {
  return planePass(plane, ps, restSpeed, begin, end, gravity, change, nullptr);
}

CollideCounts collidePlaneBalanced(const PlaneCollider& plane, ParticleSystem& ps, double restSpeed,
                                   std::size_t begin, std::size_t end, const BlockForces& forces,
                                   PlaneBalance& out) {
  PassBalance bal{ps, forces, ps.stickSpeed * ps.stickSpeed};
  double g[3];
  forces.gravity(g);
  const CollideCounts counts = planePass(plane, ps, restSpeed, begin, end, g, &out.change, &bal);
  out.speed2Before = bal.speed2Before;
  out.speed2After = bal.speed2After;
  out.contactBefore = bal.contactBefore;
  return counts;
}

}  // namespace partsim::fast
