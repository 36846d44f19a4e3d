// test_stability_collisions.cpp — fast particles against planes and spheres, and resting
// contact over long runs.
//
// Speeds: the scene format takes any finite velocity, but the blow-up guard stops every
// particle faster than [solver] max_speed, itself at most 1e12 m/s (a larger max_speed is a
// file:line:column error), and checks at frame 0 too: 1e12 m/s is the fastest any particle
// of a valid scene can move. The tests go up to it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "sim/world.h"
#include "test_helpers.h"

using testutil::worldOf;

namespace {

std::string fmt(const char* f, double a = 0, double b = 0, double c = 0, double d = 0, double e = 0,
                double g = 0, double h = 0) {
  char buf[4096];
  std::snprintf(buf, sizeof buf, f, a, b, c, d, e, g, h);
  return buf;
}

double norm(const double* a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

// Tolerance for "on the legal side": positions are doubles, so a point 1e12 m from the
// origin is only known to ~1e-4 m; allow 8 ulps of the coordinates' size (and 1 nm).
double roundingSlack(const double* x, double scale) {
  return 1e-9 + 8 * 2.2e-16 * (norm(x) + scale);
}

}  // namespace

// A particle fired at a plane (tilted, through the origin) from 1 m away at every speed up to
// 1e12 m/s, at several dt, head-on and at grazing angles (down to 1e-6 rad), with
// restitution 1 and 0: after every step it is on the legal side (within rounding), and an
// elastic bounce sends it away from the plane (it never ends up behind it later).
TEST(FastParticles, NeverTunnelThroughAPlane) {
  int cases = 0;
  for (double speed : {1e1, 1e4, 1e8, 1e12})
    for (double dt : {1e-3, 1.0 / 30, 1.0})
      for (double grazing : {1.5707963267948966, 0.3, 1e-3, 1e-6})  // angle to the plane
        for (double restitution : {1.0, 0.0}) {
          // Plane normal n = (0.6, 0.8, 0); the particle starts at 1 m along n and moves at
          // `grazing` below the plane's tangent t = (0.8, -0.6, 0).
          const double n[3] = {0.6, 0.8, 0.0}, t[3] = {0.8, -0.6, 0.0};
          double v[3];
          for (int k = 0; k < 3; ++k)
            v[k] = speed * (std::cos(grazing) * t[k] - std::sin(grazing) * n[k]);
          auto w = worldOf(fmt(R"([scene]
name = "fast"
[solver]
integrator = "symplectic-euler"
dt = %.17g
max_speed = 1e12
[[particle]]
position = [0.6, 0.8, 0.0]
velocity = [%.17g, %.17g, 0.0]
[[collider]]
type = "plane"
normal = [0.6, 0.8, 0.0]
restitution = %.17g
)",
                               dt, v[0], v[1], restitution));
          bool hit = false;
          for (int k = 1; k <= 200; ++k) {
            w->step(dt);
            const double* x = w->particles.x.data();
            const double d = x[0] * n[0] + x[1] * n[1] + x[2] * n[2];
            ASSERT_GE(d, -roundingSlack(x, 0.0))
                << "speed " << speed << " dt " << dt << " angle " << grazing << " e " << restitution
                << " step " << k;
            const double* vv = w->particles.v.data();
            hit = hit || d <= roundingSlack(x, 0.0);
            if (restitution == 1.0 && hit) {  // bounced: moving away (or along) the plane
              ASSERT_GE(vv[0] * n[0] + vv[1] * n[1], -1e-9 * speed);
            }
          }
          ++cases;
        }
  EXPECT_EQ(cases, 96);
}

// Two parallel planes 1 mm apart (a thin slot, legal between them) and a particle bouncing
// across it at up to 1e12 m/s: it stays inside the slot, within rounding, at every step.
TEST(FastParticles, StayInsideAThinSlot) {
  for (double speed : {1e2, 1e6, 1e12})
    for (double dt : {1e-3, 1.0 / 30}) {
      auto w = worldOf(fmt(R"([scene]
name = "slot"
[solver]
dt = %.17g
max_speed = 1e12
[[particle]]
position = [0.0, 0.0005, 0.0]
velocity = [%.17g, %.17g, 0.0]
[[collider]]
type = "plane"
normal = [0.0, 1.0, 0.0]
restitution = 1.0
[[collider]]
type = "plane"
point = [0.0, 0.001, 0.0]
normal = [0.0, -1.0, 0.0]
restitution = 1.0
)",
                           dt, 0.001 * speed, -speed));
      for (int k = 1; k <= 50; ++k) {
        w->step(dt);
        const double* x = w->particles.x.data();
        const double slack = roundingSlack(x, 0.0);
        ASSERT_GE(x[1], -slack) << "speed " << speed << " dt " << dt << " step " << k;
        ASSERT_LE(x[1], 0.001 + slack) << "speed " << speed << " dt " << dt << " step " << k;
      }
    }
}

// A sphere (radius 1, centre (0, 0, 0)) and particles fired at it from outside at every speed
// up to 1e12 m/s and several dt: head-on (the path ends inside, or far beyond it on the other
// side in one step), on chords that clip it near the rim (entering and leaving within one
// step), and from a start exactly on its surface heading in. No step's straight path from
// where it was to where it ends cuts into the sphere (beyond rounding): it neither ends inside
// nor passes through.
TEST(FastParticles, NeverTunnelThroughASphere) {
  int cases = 0;
  for (double speed : {1e1, 1e4, 1e8, 1e12})
    for (double dt : {1e-3, 1.0 / 30, 1.0})
      for (double offset : {0.0, 0.5, 0.999, 0.999999})  // miss distance of the path / r
        for (int start = 0; start < 2; ++start) {        // 0: 3 m away; 1: on the surface
          double x0[3] = {-3.0, offset, 0.0};
          if (start == 1) x0[0] = -std::sqrt(1.0 - offset * offset);
          auto w = worldOf(fmt(R"([scene]
name = "sphere"
[solver]
integrator = "symplectic-euler"
dt = %.17g
max_speed = 1e12
[[particle]]
position = [%.17g, %.17g, 0.0]
velocity = [%.17g, 0.0, 0.0]
[[collider]]
type = "sphere"
radius = 1.0
restitution = 0.5
)",
                               dt, x0[0], x0[1], speed));
          for (int k = 1; k <= 10; ++k) {
            const std::vector<double> before = w->particles.x;
            w->step(dt);
            const double* x = w->particles.x.data();
            // The straight path of the step, before -> x, passes no deeper than rounding into
            // the sphere: it neither ends inside nor crossed it.
            const double* a = before.data();
            const double s[3] = {x[0] - a[0], x[1] - a[1], x[2] - a[2]};
            const double ss = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
            const double u =
                ss > 0 ? std::clamp(-(a[0] * s[0] + a[1] * s[1] + a[2] * s[2]) / ss, 0.0, 1.0) : 0;
            const double closest[3] = {a[0] + u * s[0], a[1] + u * s[1], a[2] + u * s[2]};
            // Allowed: rounding, and the sagitta of a short chord between two surface points
            // (a particle that ends just inside near its entry is projected radially, up to
            // 25° from the entry: sagitta at most r (1 - cos 12.5°) = 0.0237 r).
            const double sagitta = std::min(1.0 - std::sqrt(std::max(0.0, 1.0 - ss / 4.0)), 0.0237);
            ASSERT_GE(norm(closest) - 1.0, -roundingSlack(x, 1.0) - sagitta)
                << "speed " << speed << " dt " << dt << " offset " << offset << " start " << start
                << " step " << k;
          }
          ++cases;
        }
  EXPECT_EQ(cases, 96);
}

// Resting contact, 30 s simulated: 400 particles dropped on the ground from up to 1 m (no
// inter-particle contact in partsim, so they all rest on the plane) and particles on a plane
// tilted by 20° with friction 0.5 (> tan 20° = 0.36: below the slip angle). After they settle
// (5 s), for 25 s: none sinks below its plane by more than 1 nm, none moves faster than
// 1 mm/s (no jitter), and those on the slope do not creep by more than 1 mm.
TEST(RestingContact, NoSinkingNoJitterNoCreepFor30Seconds) {
  auto w = worldOf(R"([scene]
name = "rest"
seed = 7
[solver]
integrator = "symplectic-euler"
dt = 0.004
[[particles]]
count = 400
min = [-2.0, 0.05, -2.0]
max = [2.0, 1.0, 2.0]
velocity_jitter = 0.5
[[force]]
type = "gravity"
[[collider]]
type = "plane"
restitution = 0.3
friction = 0.3
)");
  auto slope = worldOf(R"([scene]
name = "slope"
[solver]
integrator = "symplectic-euler"
dt = 0.004
[[particle]]
position = [0.0, 0.0, 0.0]
[[particle]]
position = [1.0, 0.36397023426620234, 0.0]
velocity = [0.0, -0.1, 0.0]
[[particle]]
position = [-1.0, -0.36397023426620234, 0.5]
[[force]]
type = "gravity"
[[collider]]
type = "plane"
normal = [-0.3420201433256687, 0.9396926207859084, 0.0]
restitution = 0.0
friction = 0.5
)");
  const double n[3] = {-0.3420201433256687, 0.9396926207859084, 0.0};
  std::vector<double> settled;
  double deepest = 0.0, fastest = 0.0, creep = 0.0;
  for (int k = 1; k <= 30 * 30; ++k) {
    w->advanceTo(k / 30.0);
    slope->advanceTo(k / 30.0);
    ASSERT_NO_THROW(w->checkStable());
    ASSERT_NO_THROW(slope->checkStable());
    if (k == 5 * 30) settled = slope->particles.x;
    if (k <= 5 * 30) continue;
    const auto& ps = w->particles;
    for (std::size_t i = 0; i < ps.count(); ++i) {
      deepest = std::min(deepest, ps.x[3 * i + 1]);
      fastest = std::max(fastest, norm(&ps.v[3 * i]));
    }
    const auto& qs = slope->particles;
    for (std::size_t i = 0; i < qs.count(); ++i) {
      const double* x = &qs.x[3 * i];
      deepest = std::min(deepest, x[0] * n[0] + x[1] * n[1] + x[2] * n[2]);
      fastest = std::max(fastest, norm(&qs.v[3 * i]));
      const double d[3] = {x[0] - settled[3 * i], x[1] - settled[3 * i + 1],
                           x[2] - settled[3 * i + 2]};
      creep = std::max(creep, norm(d));
    }
  }
  std::printf("    deepest %.3g m, fastest %.3g m/s, creep on the slope %.3g m\n", deepest, fastest,
              creep);
  EXPECT_GE(deepest, -1e-9);
  EXPECT_LE(fastest, 1e-3);
  EXPECT_LE(creep, 1e-3);
}

// A particle dropped on a frictionless sphere just off its top slides down and off it, and a
// second collider it never touches (a plane 50 m below) changes nothing: the same path to
// 1e-6 m, with the energy conserved to O(dt) while it slides (no friction, no bounce: the
// contact force does no work).
TEST(RestingContact, AFrictionlessSphereLetsAParticleSlideOffWhateverElseTheSceneHas) {
  const std::string base = R"([scene]
name = "slide"
[solver]
integrator = "symplectic-euler"
dt = 0.001
[[particle]]
position = [-1.45, 1.87, 0.0]
[[force]]
type = "gravity"
[[collider]]
type = "sphere"
center = [-1.5, 1.3, 0.0]
radius = 0.56
restitution = 0.0
friction = 0.0
)";
  auto alone = worldOf(base);
  auto withPlane = worldOf(base + "[[collider]]\ntype = \"plane\"\npoint = [0.0, -50.0, 0.0]\n");
  const auto energy = [](const partsim::World& w) {
    const double* v = w.particles.v.data();
    return 0.5 * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) + 9.81 * w.particles.x[1];
  };
  double apart = 0.0, e0 = 0.0, drift = 0.0;
  for (int k = 1; k <= 90; ++k) {  // 3 s at 30 frames per second
    alone->advanceTo(k / 30.0);
    withPlane->advanceTo(k / 30.0);
    const double* a = alone->particles.x.data();
    const double* b = withPlane->particles.x.data();
    const double d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
    apart = std::max(apart, norm(d));
    const double onSphere = withPlane->colliders[0]->distance(b);
    if (k == 15) e0 = energy(*withPlane);  // landed on it by 0.5 s
    if (k > 15 && onSphere < 1e-6) drift = std::max(drift, std::abs(energy(*withPlane) - e0));
  }
  EXPECT_LT(apart, 1e-6) << "the plane 50 m below changed the path";
  EXPECT_LT(withPlane->particles.x[1], 1.3 - 0.56) << "still on the sphere after 3 s";
  EXPECT_LT(alone->particles.x[1], 1.3 - 0.56);
  EXPECT_LT(drift, 0.02 * 9.81 * 0.56) << "energy changed while sliding";
}
