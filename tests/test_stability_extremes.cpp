// test_stability_extremes.cpp — degenerate and extreme inputs that must stay finite.
// Invariants: coincident particles under softened attraction feel no force and stay
// finite (and their centre of mass moves as the total momentum says); a zero-rest-length
// spring at a length of ~1e-12 m (or exactly 0) gives finite forces and finite motion,
// under explicit and implicit methods; masses from 1e-6 to 1e6 kg in one scene all fall
// at g (the closed form y0 − g t²/2, exact for velocity Verlet); and where a NaN cannot be
// avoided (unsoftened attraction at 1e-160 m) the blow-up guard stops the run (exit 3)
// instead of letting it through.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "core/error.h"
#include "sim/world.h"
#include "test_helpers.h"

using testutil::worldOf;

namespace {
bool allFinite(const std::vector<double>& a) {
  for (double c : a)
    if (!std::isfinite(c)) return false;
  return true;
}
}  // namespace

TEST(Extremes, CoincidentParticlesUnderSoftenedAttractionStayFinite) {
  for (const char* method : {"symplectic-euler", "rk4", "implicit-euler", "dopri5"}) {
    auto w = worldOf(std::string(R"([scene]
name = "coincident"
[solver]
integrator = ")") + method +
                     R"("
dt = 0.01
[[particle]]
position = [0.0, 1.0, 0.0]
velocity = [1.0, 0.0, 0.0]
[[particle]]
position = [0.0, 1.0, 0.0]
velocity = [-1.0, 0.0, 0.0]
mass = 3.0
[[particle]]
position = [0.0, 1.0, 0.0]
[[force]]
type = "attraction"
k = 10.0
softening = 0.01
)");
    for (int k = 1; k <= 60; ++k) {
      w->advanceTo(k / 30.0);
      ASSERT_NO_THROW(w->checkStable()) << method;
      ASSERT_TRUE(allFinite(w->particles.x) && allFinite(w->particles.v)) << method;
    }
    // Momentum (1·1 + 3·(−1) + 0 = −2 kg·m/s along x) is conserved by the pair forces, so
    // the centre of mass moves at −2/5 m/s: at t = 2 s it is at x = −0.8 m.
    const auto& ps = w->particles;
    double cm = 0.0;
    for (std::size_t i = 0; i < 3; ++i) cm += ps.mass[i] * ps.x[3 * i];
    EXPECT_NEAR(cm / 5.0, -0.8, 1e-6) << method;
  }
}

TEST(Extremes, UnsoftenedAttractionAtZeroDistanceIsForceFreeOrStoppedByTheGuard) {
  // Exactly coincident: no direction, no force (finite). 1e-160 m apart: r² underflows to a
  // denormal and the force overflows; the guard must catch that (exit 3), never pass a NaN.
  for (const char* offset : {"0.0", "1e-160"}) {
    auto w = worldOf(std::string(R"([scene]
name = "unsoftened"
[[particle]]
position = [0.0, 0.0, 0.0]
[[particle]]
position = [)") + offset +
                     R"(, 0.0, 0.0]
[[force]]
type = "attraction"
k = 1.0
)");
    bool stopped = false;
    for (int k = 1; k <= 10 && !stopped; ++k) {
      w->advanceTo(k / 30.0);
      try {
        w->checkStable();
      } catch (const partsim::UnstableError&) {
        stopped = true;
      }
      if (!stopped) {
        ASSERT_TRUE(allFinite(w->particles.x) && allFinite(w->particles.v)) << offset;
      }
    }
    if (std::string(offset) == "0.0") {
      EXPECT_FALSE(stopped);
      EXPECT_EQ(w->particles.x[0], 0.0);
    }
  }
}

TEST(Extremes, NearlyZeroLengthSpringsGiveFiniteForces) {
  for (const char* method : {"symplectic-euler", "verlet", "rk4", "implicit-euler"})
    for (const char* gap : {"1e-12", "0.0"}) {
      auto w = worldOf(std::string(R"([scene]
name = "zero-spring"
[solver]
integrator = ")") + method +
                       R"("
dt = 0.001
[[particle]]
position = [0.0, 1.0, 0.0]
[[particle]]
position = [)" + gap + R"(, 1.0, 0.0]
velocity = [0.0, 0.0, 1e-12]
[[spring]]
a = 0
b = 1
ks = 1000.0
kd = 1.0
rest = 0.0
[[force]]
type = "gravity"
)");
      auto& ps = w->particles;
      for (int k = 1; k <= 30; ++k) {
        w->advanceTo(k / 30.0);
        ASSERT_NO_THROW(w->checkStable()) << method << " " << gap;
        // The springs' forces themselves are finite (computeForces at this state).
        ps.computeForces();
        ASSERT_TRUE(allFinite(ps.f)) << method << " " << gap;
      }
      // Internal forces cancel: the pair's centre of mass falls freely, y = 1 − g t²/2 (to
      // the integrator's error on a constant acceleration: first order for the Euler kind).
      const double cmY = 0.5 * (ps.x[1] + ps.x[4]);
      EXPECT_NEAR(cmY, 1.0 - 0.5 * 9.81, 0.01) << method << " " << gap;
      // And the pair stays together (rest length 0, damped): within a millimetre.
      EXPECT_LT(std::hypot(ps.x[0] - ps.x[3], ps.x[1] - ps.x[4], ps.x[2] - ps.x[5]), 1e-3)
          << method << " " << gap;
    }
}

// Particles of 1e-6, 1, 1e6 kg side by side (and a 1e-6 kg one on a spring to a 1e6 kg one), under
// gravity, with velocity Verlet (exact for constant acceleration) and with implicit Euler (CG on a
// mass matrix spanning 12 orders of magnitude): all stay finite; the free ones fall at g exactly as
// y0 − g t²/2 under Verlet; the spring pair's heavy end falls at g (the light one cannot pull it:
// 1e-12 of its weight).
TEST(Extremes, MassesFrom1eMinus6To1e6FallAtG) {
  for (const char* method : {"verlet", "implicit-euler"}) {
    auto w = worldOf(std::string(R"([scene]
name = "masses"
[solver]
integrator = ")") + method +
                     R"("
dt = 0.001
[[particle]]
position = [0.0, 10.0, 0.0]
mass = 1e-6
[[particle]]
position = [1.0, 10.0, 0.0]
mass = 1.0
[[particle]]
position = [2.0, 10.0, 0.0]
mass = 1e6
[[particle]]
position = [3.0, 10.0, 0.0]
mass = 1e6
[[particle]]
position = [3.0, 9.0, 0.0]
mass = 1e-6
[[spring]]
a = 3
b = 4
ks = 1e-3
kd = 1e-6
[[force]]
type = "gravity"
)");
    const auto& ps = w->particles;
    for (int k = 1; k <= 30; ++k) {
      w->advanceTo(k / 30.0);
      ASSERT_NO_THROW(w->checkStable()) << method;
      ASSERT_TRUE(allFinite(ps.x) && allFinite(ps.v)) << method;
    }
    const double t = 1.0, fall = 10.0 - 0.5 * 9.81 * t * t;
    // Verlet: exact to rounding; implicit Euler: first order, error g h t / 2 = 5 mm.
    const double tol = std::string(method) == "verlet" ? 1e-9 : 6e-3;
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(ps.x[3 * i + 1], fall, tol) << method << " " << i;
    // The light particle hangs 1 m below on the spring (ks/m = 1e3 s⁻²; both fall, so it
    // only oscillates about the rest length by at most mg/ks = 1 cm): it falls with its
    // partner.
    EXPECT_NEAR(ps.x[13], fall - 1.0, 0.03) << method;
  }
}
