// test_particle_contacts.cpp — [collisions] particles = true (sim/particle_contacts.h)
// against closed forms: a head-on impact of two masses with restitution e, an oblique one with
// Coulomb friction (sliding and sticking), Newton's cradle, a ball resting at its radius on
// the ground, fast balls that cannot pass through each other or a plane, a ball landing on a
// ball under every integrator; and the scene keys (validated, absent = no stage), the block
// fast path (same bits as the reference), detection by runs of candidates (the same bits as
// one at a time), and a cloth's own pairs skipped.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "contact_scene_text.h"
#include "core/fast_paths.h"
#include "solvers/integrator.h"
#include "test_helpers.h"

using namespace partsim;
using testutil::errorOf;
using testutil::kHead;
using testutil::worldOf;

namespace {

using namespace contacttext;

std::string ground(double e, double mu) { return plane(e, mu); }

V3 pos(const World& w, std::size_t i) {
  return {w.particles.x[3 * i], w.particles.x[3 * i + 1], w.particles.x[3 * i + 2]};
}
V3 vel(const World& w, std::size_t i) {
  return {w.particles.v[3 * i], w.particles.v[3 * i + 1], w.particles.v[3 * i + 2]};
}
double dist(const V3& a, const V3& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}
double norm(const V3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

}  // namespace

// Two spheres on the x axis, m1 at v1 towards m2 at v2: after the impact
// v1' = (m1 v1 + m2 v2 − m2 e (v1 − v2)) / (m1 + m2), v2' = (m1 v1 + m2 v2 + m1 e (v1 − v2)) /
// (m1 + m2), each moving on from the contact point at the moment of touching; never overlapping.
TEST(ParticleContacts, HeadOnImpactGivesTheClosedForm) {
  struct Case {
    double m1, m2, e;
  };
  for (const Case c : {Case{1, 3, 0.5}, Case{2, 2, 1.0}, Case{1, 1, 0.0}, Case{5, 1, 0.8}}) {
    const double r = 0.1, v1 = 2.0, v2 = -1.0, x2 = 1.0;
    auto w = worldOf(kHead + solver("symplectic-euler", 1e-3) + collisions(c.e, 0.0) +
                     ball({0, 0, 0}, {v1, 0, 0}, c.m1, r) + ball({x2, 0, 0}, {v2, 0, 0}, c.m2, r));
    const double M = c.m1 + c.m2, p = c.m1 * v1 + c.m2 * v2;
    const double v1After = (p - c.m2 * c.e * (v1 - v2)) / M;
    const double v2After = (p + c.m1 * c.e * (v1 - v2)) / M;
    const double tc = (x2 - 2 * r) / (v1 - v2);  // the moment of touching
    const std::string what = "m1 " + num(c.m1) + " m2 " + num(c.m2) + " e " + num(c.e);
    for (int frame = 1; frame <= 30; ++frame) {
      const double t = frame / 30.0;
      w->advanceTo(t);
      EXPECT_GE(dist(pos(*w, 0), pos(*w, 1)), 2 * r * (1 - 1e-9)) << what << " t " << t;
      if (t < tc + 0.01) continue;
      EXPECT_NEAR(vel(*w, 0)[0], v1After, 1e-9) << what;
      EXPECT_NEAR(vel(*w, 1)[0], v2After, 1e-9) << what;
      // Positions: from the contact point at tc on with the new velocities (the impulse acts
      // from the moment of touching, not from the start of the step it fell in).
      EXPECT_NEAR(pos(*w, 0)[0], v1 * tc + v1After * (t - tc), 1e-6) << what;
      EXPECT_NEAR(pos(*w, 1)[0], x2 + v2 * tc + v2After * (t - tc), 1e-6) << what;
      EXPECT_EQ(vel(*w, 0)[1], 0.0);
    }
  }
}

// Sphere 1 (mass m1) hits sphere 2 (m2, at rest) off-centre. At touching the normal n is the
// line of centres; with u the relative velocity, P_n = (1 + e) m |u·n| (m = m1 m2 / (m1 + m2))
// and the friction impulse P_t = min(μ P_n, m |u_t|) against the sliding u_t: sliding for small
// μ, sticking (u_t stopped) for large μ. Always |P_t| <= μ P_n.
TEST(ParticleContacts, ObliqueImpactWithFrictionGivesTheClosedForm) {
  for (const double mu : {0.05, 1.0}) {
    const double r = 0.1, m1 = 1.0, m2 = 2.0, e = 0.6, b = 0.12;  // b: the offset across
    const V3 v1{3.0, 0.0, 0.0};
    auto w = worldOf(kHead + solver("symplectic-euler", 1e-3) + collisions(e, mu) +
                     ball({-1.0, b, 0}, v1, m1, r) + ball({0, 0, 0}, {0, 0, 0}, m2, r));
    // Touching where |(x1 − x2)| = 2r: x1 = (−sqrt(4r² − b²), b, 0).
    const V3 n{std::sqrt(4 * r * r - b * b) / (2 * r), -b / (2 * r), 0.0};  // from 1 to 2
    const double m = m1 * m2 / (m1 + m2), un = -(v1[0] * n[0]);             // u = v2 − v1
    const double pn = (1 + e) * m * -un;
    const V3 ut{-v1[0] - un * n[0], -un * n[1], 0.0};
    const double utLen = norm(ut), pt = std::min(mu * pn, m * utLen);
    V3 P;  // on sphere 2
    for (int d = 0; d < 3; ++d) P[d] = pn * n[d] - pt * ut[d] / utLen;
    w->advanceTo(1.0);
    for (int d = 0; d < 3; ++d) {
      EXPECT_NEAR(vel(*w, 1)[d], P[d] / m2, 1e-5) << "mu " << mu << " axis " << d;
      EXPECT_NEAR(vel(*w, 0)[d], v1[d] - P[d] / m1, 1e-5) << "mu " << mu << " axis " << d;
    }
    // The invariant itself, from sphere 2's momentum: tangential <= μ · normal.
    const V3 got{m2 * vel(*w, 1)[0], m2 * vel(*w, 1)[1], m2 * vel(*w, 1)[2]};
    const double gn = got[0] * n[0] + got[1] * n[1];
    const V3 gt{got[0] - gn * n[0], got[1] - gn * n[1], got[2]};
    // (1e-4: the spheres count as touching within 1e-6 of 2r, which turns n by ~1e-6.)
    EXPECT_LE(norm(gt), mu * gn * (1 + 1e-4)) << "mu " << mu;
    EXPECT_GE(dist(pos(*w, 0), pos(*w, 1)), 2 * r * (1 - 1e-9));
  }
}

// A row of touching equal balls, the first hit by one more at speed v, e = 1: the far ball
// leaves at v, all others stand still (the impacts pass pair by pair along the row).
TEST(ParticleContacts, NewtonsCradlePassesTheSpeedToTheFarBall) {
  const double r = 0.05, v = 1.0;
  const int n = 6;
  std::string text = kHead + solver("symplectic-euler", 1e-3) + collisions(1.0, 0.0) +
                     ball({-0.5, 0, 0}, {v, 0, 0}, 0.1, r);
  for (int k = 0; k < n; ++k) text += ball({2 * r * k, 0, 0}, {0, 0, 0}, 0.1, r);
  auto w = worldOf(text);
  w->advanceTo(1.0);
  EXPECT_NEAR(vel(*w, n)[0], v, 1e-9);
  for (int k = 0; k < n; ++k) EXPECT_NEAR(norm(vel(*w, k)), 0.0, 1e-9) << "ball " << k;
  // The struck balls have not moved; the far one left at the moment of impact.
  for (int k = 1; k < n; ++k) EXPECT_NEAR(pos(*w, k)[0], 2 * r * (k - 1), 1e-6) << "ball " << k;
  const double tc = (0.5 - 2 * r) / v;
  EXPECT_NEAR(pos(*w, n)[0], 2 * r * (n - 1) + v * (1.0 - tc), 1e-6);
}

// Dropped onto the ground plane (a collider met at the particle's radius), a ball comes to
// rest with its centre at height r, within 1e-3 r, and stays there.
TEST(ParticleContacts, ABallRestsOnTheGroundAtItsRadius) {
  for (const double dt : {1e-3, 1.0 / 60}) {
    const double r = 0.1;
    auto w = worldOf(kHead + "fps = 60\n" + solver("symplectic-euler", dt) + collisions(0.5, 0.3) +
                     kGravity + ground(0.5, 0.3) + ball({0, 0.5, 0}, {0.2, 0, 0}, 1.0, r));
    for (int f = 1; f <= 240; ++f) {
      w->advanceTo(f / 60.0);
      ASSERT_GE(pos(*w, 0)[1], r * (1 - 1e-3)) << "dt " << dt << " t " << f / 60.0;
      if (f < 120) continue;
      EXPECT_NEAR(pos(*w, 0)[1], r, 1e-3 * r) << "dt " << dt << " t " << f / 60.0;
      EXPECT_LT(norm(vel(*w, 0)), 1e-3) << "dt " << dt;
    }
  }
}

// Two small balls meeting head-on at 10 m/s each, moving 10 radii per step: the swept test
// finds them, they bounce instead of passing through. The same ball at 50 m/s onto a plane.
TEST(ParticleContacts, FastBallsDoNotPassThroughEachOtherOrAPlane) {
  const double r = 0.01, dt = 0.01;
  auto w = worldOf(kHead + solver("symplectic-euler", dt) + collisions(1.0, 0.0) +
                   ball({-0.3, 0, 0}, {10, 0, 0}, 1.0, r) + ball({0.3, 0, 0}, {-10, 0, 0}, 1.0, r));
  w->advanceTo(0.1);
  EXPECT_NEAR(vel(*w, 0)[0], -10.0, 1e-9);
  EXPECT_NEAR(vel(*w, 1)[0], 10.0, 1e-9);
  EXPECT_LT(pos(*w, 0)[0], pos(*w, 1)[0]);
  EXPECT_GE(dist(pos(*w, 0), pos(*w, 1)), 2 * r * (1 - 1e-9));

  auto p = worldOf(kHead + solver("symplectic-euler", dt) + collisions(1.0, 0.0) +
                   ground(1.0, 0.0) + ball({0, 1.0, 0}, {0, -50, 0}, 1.0, r));
  for (int f = 1; f <= 10; ++f) {
    p->advanceTo(f * 0.01);
    ASSERT_GE(pos(*p, 0)[1], r * (1 - 1e-9)) << "step " << f;
  }
  EXPECT_NEAR(vel(*p, 0)[1], 50.0, 1e-9);
}

// A ball dropped onto a ball resting on the ground, under every integrator: both come to rest,
// stacked at heights r and 3r.
TEST(ParticleContacts, ABallLandsOnABallAndRestsUnderEveryIntegrator) {
  const double r = 0.05;
  for (const std::string& method : integratorNames()) {
    auto w =
        worldOf(kHead + solver(method, 2e-3) + collisions(0.3, 0.5) + kGravity + ground(0.3, 0.5) +
                ball({0, r, 0}, {0, 0, 0}, 0.2, r) + ball({0.01, 0.4, 0}, {0, 0, 0}, 0.2, r));
    for (int f = 1; f <= 90; ++f) {
      w->advanceTo(f / 30.0);
      ASSERT_GE(dist(pos(*w, 0), pos(*w, 1)), 2 * r * (1 - 0.02)) << method << " t " << f / 30.0;
    }
    EXPECT_NEAR(pos(*w, 0)[1], r, 1e-3) << method;
    EXPECT_NEAR(pos(*w, 1)[1], 3 * r, 1e-3) << method;
    EXPECT_LT(norm(vel(*w, 0)), 0.02) << method;
    EXPECT_LT(norm(vel(*w, 1)), 0.02) << method;
  }
}

// Without [collisions] particles = true no contact stage exists; the keys are validated with
// file:line:column.
TEST(ParticleContacts, TheSceneKeysAreOptionalAndValidated) {
  const std::string two = ball({0, 0, 0}, {1, 0, 0}, 1, 0.1) + ball({1, 0, 0}, {0, 0, 0}, 1, 0.1);
  EXPECT_EQ(worldOf(kHead + two)->particleContacts, nullptr);
  EXPECT_EQ(worldOf(kHead + "[collisions]\nparticles = false\n" + two)->particleContacts, nullptr);
  auto w = worldOf(kHead + collisions(0.25, 0.75, 7) + two);
  ASSERT_NE(w->particleContacts, nullptr);
  EXPECT_EQ(w->particleContacts->params().restitution, 0.25);
  EXPECT_EQ(w->particleContacts->params().friction, 0.75);
  EXPECT_EQ(w->particleContacts->params().iterations, 7);
  // Defaults as documented.
  auto d = worldOf(kHead + "[collisions]\nparticles = true\n" + two);
  EXPECT_EQ(d->particleContacts->params().restitution, 0.5);
  EXPECT_EQ(d->particleContacts->params().friction, 0.3);
  EXPECT_EQ(d->particleContacts->params().iterations, 10);

  EXPECT_CONTAINS(errorOf(kHead + "[collisions]\nparticles = true\nrestitution = 1.5\n"),
                  "bad.toml:5:15: [collisions] restitution: expected a restitution in [0, 1]");
  EXPECT_CONTAINS(errorOf(kHead + "[collisions]\nfriction = -1\n"),
                  "bad.toml:4:12: [collisions] friction:");
  EXPECT_CONTAINS(errorOf(kHead + "[collisions]\niterations = 0\n"),
                  "bad.toml:4:14: [collisions] iterations:");
  EXPECT_CONTAINS(errorOf(kHead + "[collisions]\nparticle = true\n"),
                  "[collisions] particle: unknown key; did you mean 'particles'?");
  EXPECT_CONTAINS(errorOf(kHead + "[collisions]\nparticles = 1\n"), "bad.toml:4:13:");
  EXPECT_CONTAINS(
      errorOf(kHead + "[collisions]\nparticles = true\n[[field]]\ntype = \"uniform\"\n"),
      "bad.toml:4:13: [collisions] particles: a scene with velocity fields");
}

// The block fast path (integrate in blocks, then the contact stage) gives the reference
// path's bits.
TEST(ParticleContacts, BlockSteppingGivesTheReferenceBits) {
  const std::string text = kHead + solver("rk4", 2e-3) + collisions(0.6, 0.3) + kGravity +
                           ground(0.5, 0.2) +
                           "[[particles]]\ncount = 600\nmin = [-0.3, 0.1, -0.3]\nmax = [0.3, 1.0, "
                           "0.3]\nradius = 0.03\nvelocity_jitter = 1.0\n";
  ParticleState state[2];
  for (const bool fastPaths : {true, false}) {
    fast::setEnabled(fastPaths);
    auto w = worldOf(text);
    EXPECT_TRUE(w->steppedInBlocks());
    w->advanceTo(0.5);
    fast::setEnabled(true);
    state[fastPaths] = w->particles.particleState();
    EXPECT_GT(w->particleContacts->lastContacts, 100);
  }
  EXPECT_EQ(std::memcmp(state[0].x.data(), state[1].x.data(), state[0].x.size() * 8), 0);
  EXPECT_EQ(std::memcmp(state[0].v.data(), state[1].v.data(), state[0].v.size() * 8), 0);
  ASSERT_EQ(state[0].contactImpulses.size(), state[1].contactImpulses.size());
}

// Detection tests a run of the grid's candidates at once (the reach test without a branch),
// the reference one candidate at a time: the same contacts in the same order, so the same
// bits. Blocks of several detection chunks, of two radii (a row of cells holds several
// contacts of a ball), some balls fast; then the same with a block 30 m away (a sparse grid,
// whose runs are single points).
TEST(ParticleContacts, RunDetectionGivesTheReferenceBits) {
  const auto block = [](int count, const std::string& min, const std::string& max, double r,
                        double jitter) {
    return "[[particles]]\ncount = " + std::to_string(count) + "\nmin = " + min + "\nmax = " + max +
           "\nradius = " + num(r) + "\nvelocity_jitter = " + num(jitter) + "\n";
  };
  const std::string dense = kHead + solver("symplectic-euler", 1.0 / 60) + collisions(0.4, 0.3) +
                            kGravity + ground(0.4, 0.3) +
                            block(1200, "[-0.35, 0.04, -0.35]", "[0.35, 0.5, 0.35]", 0.03, 0.5) +
                            block(1200, "[-0.35, 0.04, -0.35]", "[0.35, 0.5, 0.35]", 0.01, 0.5);
  const std::string sparse =
      dense + block(1100, "[30.0, 0.05, 0.0]", "[30.4, 0.6, 0.4]", 0.02, 3.0);
  for (const std::string& text : {dense, sparse}) {
    ParticleState state[2];
    long long contacts[2] = {};
    for (const bool reference : {true, false}) {
      auto w = worldOf(text);
      w->particleContacts->useReferenceDetection(reference);
      w->advanceTo(0.5);
      state[reference] = w->particles.particleState();
      contacts[reference] = w->particleContacts->contacts;
    }
    EXPECT_GT(contacts[0], 50000);
    EXPECT_EQ(contacts[0], contacts[1]);
    EXPECT_EQ(std::memcmp(state[0].x.data(), state[1].x.data(), state[0].x.size() * 8), 0);
    EXPECT_EQ(std::memcmp(state[0].v.data(), state[1].v.data(), state[0].v.size() * 8), 0);
    ASSERT_EQ(state[0].contactImpulses.size(), state[1].contactImpulses.size());
    for (std::size_t k = 0; k < state[0].contactImpulses.size(); ++k) {
      const auto &p = state[0].contactImpulses[k], &q = state[1].contactImpulses[k];
      EXPECT_TRUE(p.a == q.a && p.b == q.b && p.normal == q.normal) << k;
    }
  }
}

// A heavy ball dropped onto a cloth hanging by its corners rests on it: the cloth's particles
// stop the ball, while the cloth's own neighbours (closer than two radii) do not push each
// other apart.
TEST(ParticleContacts, ABallRestsOnAClothWhoseOwnPairsAreSkipped) {
  auto w = worldOf(kHead + solver("implicit-euler", 1.0 / 240) + collisions(0.0, 0.5) + kGravity +
                   "[[cloth]]\norigin = [-0.5, 1.0, 0.5]\nresolution = [21, 21]\nradius = 0.04\n"
                   "pins = [\"corners\"]\nks_structural = 2000\n" +
                   ball({0, 1.5, 0}, {0, 0, 0}, 0.05, 0.1));
  const std::size_t ballIndex = 0, first = 1, nu = 21;
  const double spacing = 1.0 / 20;
  w->advanceTo(4.0);
  // The ball lies on the cloth particle under it (centres r_ball + r_cloth apart) and moves
  // with it as the cloth still swings gently.
  const std::size_t centre = first + 10 * nu + 10;
  EXPECT_NEAR(dist(pos(*w, ballIndex), pos(*w, centre)), 0.14, 2e-3);
  const V3 vb = vel(*w, ballIndex), vc = vel(*w, centre);
  EXPECT_LT(dist(vb, vc), 0.01);
  EXPECT_LT(norm(vb), 0.05);
  // Neighbouring cloth particles stay near their rest spacing (0.05 < 2·0.04).
  for (std::size_t j = 0; j < nu; ++j)
    for (std::size_t i = 0; i + 1 < nu; ++i) {
      const double l = dist(pos(*w, first + j * nu + i), pos(*w, first + j * nu + i + 1));
      ASSERT_LT(l, 1.3 * spacing) << i << ", " << j;
    }
}

// A [[particles]] block is placed at random, overlapping; with contacts on, the builder pushes
// the spheres apart (positions only) before frame 0: no pair overlaps, none is under the
// ground, and no velocity changed.
TEST(ParticleContacts, ARandomBlockStartsWithoutOverlap) {
  const std::string block =
      "[[particles]]\ncount = 400\nmin = [-0.3, 0.0, -0.3]\nmax = [0.3, 0.4, 0.3]\nradius = "
      "0.03\nvelocity_jitter = 1.0\n";
  auto points = worldOf(kHead + ground(0.5, 0.5) + block);
  auto w = worldOf(kHead + collisions(0.5, 0.5) + ground(0.5, 0.5) + block);
  const ParticleState& p = w->particles;
  double worst = 0.0, before = 0.0;
  for (std::size_t i = 0; i < p.count(); ++i) {
    EXPECT_GE(p.x[3 * i + 1], 0.03 - 1e-4 * 0.06 * (1 + 1e-9));
    EXPECT_EQ(vel(*w, i), vel(*points, i));
    for (std::size_t j = i + 1; j < p.count(); ++j) {
      worst = std::max(worst, 0.06 - dist(pos(*w, i), pos(*w, j)));
      before = std::max(before, 0.06 - dist(pos(*points, i), pos(*points, j)));
    }
  }
  EXPECT_GT(before, 0.01);        // the block did overlap
  EXPECT_LE(worst, 1e-4 * 0.06);  // what the projection leaves: 1e-4 of r_i + r_j
}

// A ball in a box container under gravity tilted into a corner comes to rest touching the
// floor and both walls (one contact per face it touches, Collider::surfacesNear), its centre
// r from each.
TEST(ParticleContacts, ABallRestsInTheCornerOfABox) {
  const double r = 0.1;
  auto w = worldOf(kHead + solver("symplectic-euler", 1e-3) + collisions(0.5, 0.3) +
                   "[[force]]\ntype = \"gravity\"\ng = [-4, -9.81, -4]\n"
                   "[[collider]]\ntype = \"box\"\nmin = [-1, 0, -1]\nmax = [1, 2, 1]\n"
                   "restitution = 0.2\nfriction = 0.1\n" +
                   ball({-0.5, 0.5, -0.5}, {0, 0, 0}, 1.0, r));
  for (int f = 1; f <= 90; ++f) {
    w->advanceTo(f / 30.0);
    const V3 x = pos(*w, 0);
    ASSERT_GE(x[0], -1 + r * (1 - 1e-3)) << "t " << f / 30.0;
    ASSERT_GE(x[1], r * (1 - 1e-3)) << "t " << f / 30.0;
    ASSERT_GE(x[2], -1 + r * (1 - 1e-3)) << "t " << f / 30.0;
  }
  const V3 x = pos(*w, 0);
  EXPECT_NEAR(x[0], -1 + r, 1e-3 * r);
  EXPECT_NEAR(x[1], r, 1e-3 * r);
  EXPECT_NEAR(x[2], -1 + r, 1e-3 * r);
  EXPECT_LT(norm(vel(*w, 0)), 1e-3);
}
