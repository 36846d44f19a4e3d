// test_implicit_precond.cpp — the preconditioners and the warm start of implicit-euler's
// conjugate gradients (solvers/implicit_euler.cpp). A preconditioner changes how fast CG
// converges, never what it converges to: the block-Jacobi blocks are A's 3×3 diagonal blocks
// (checked against A·e_k from the system product on a small stretched, pinned, damped cloth,
// and, for particles pressed against a collider, against the filtered S A S), and at a tight
// tolerance every preconditioner (block Jacobi, multilevel) and the warm start give the same
// trajectory as the mass diagonal — pinned, free and on the ground, while contacts come and go;
// at the scenes' CG 1e-4 the multilevel one needs fewer iterations than block Jacobi.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <vector>

#include "sim/particle_system.h"
#include "sim/world.h"
#include "solvers/implicit_euler.h"
#include "test_helpers.h"

using namespace partsim;
using testutil::kHead;
using testutil::worldOf;

namespace {

using Pre = ImplicitEuler::Preconditioner;

// A 6 × 5 cloth (or nu × nu, the same material) with its corners pinned, drag, gravity, at `y`
// above a ground plane (none if y < 0), stiff enough that CG needs many iterations.
std::string clothScene(double tol, double y, int nu = 0) {
  std::ostringstream s;
  s << kHead << "[solver]\nintegrator = \"implicit-euler\"\ndt = 0.0166666667\n"
    << "cg_max_iterations = 1000\ncg_tolerance = " << tol << "\n[[cloth]]\norigin = [-0.5, "
    << (y < 0 ? 1.0 : y) << ", 0.5]\nu = [1.0, 0.0, 0.0]\nv = [0.0, 0.0, -1.0]\nresolution = ["
    << (nu ? nu : 6) << ", " << (nu ? nu : 5) << "]\nmass = " << (nu ? 0.3 : 0.03)
    << "\nks_structural = 200.0\nkd_structural = 0.05\nks_shear = 100.0\n"
    << "kd_shear = 0.02\nks_bend = 20.0\nkd_bend = 0.005\npins = "
    << (y < 0 ? "[\"corners\"]" : "[]")
    << "\n[[force]]\ntype = \"gravity\"\n[[force]]\ntype = \"drag\"\nk = 0.001\n";
  if (y >= 0)
    s << "[[collider]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\n"
      << "restitution = 0.0\nfriction = 0.3\n";
  return s.str();
}

ImplicitEuler& implicitOf(World& w) { return dynamic_cast<ImplicitEuler&>(*w.integrator); }

// A's column k by the system product (A e_k), unfiltered.
std::vector<double> column(ParticleSystem& ps, std::size_t k) {
  std::vector<double> e(3 * ps.count(), 0.0), out(3 * ps.count(), 0.0);
  e[k] = 1.0;
  ps.systemProduct(e.data(), out.data());
  return out;
}

// blocks (xx yy zz xy xz yz) of particle i against A's diagonal block from the product.
void expectBlocksAreTheDiagonalOfA(ParticleSystem& ps, const std::vector<double>& blocks) {
  static constexpr int kRow[6] = {0, 1, 2, 0, 0, 1}, kCol[6] = {0, 1, 2, 1, 2, 2};
  for (std::size_t i = 0; i < ps.count(); ++i)
    for (int e = 0; e < 6; ++e) {
      const std::vector<double> c = column(ps, 3 * i + static_cast<std::size_t>(kCol[e]));
      const double a = c[3 * i + static_cast<std::size_t>(kRow[e])];
      EXPECT_NEAR(blocks[6 * i + static_cast<std::size_t>(e)], a, 1e-12 * (1.0 + std::abs(a)))
          << "particle " << i << " entry " << e;
    }
}

// Both worlds take one step of 1/60 s; returns the largest difference of their positions and
// of their velocities times the step (metres).
double stepBoth(World& a, World& b) {
  a.step(1.0 / 60);
  b.step(1.0 / 60);
  double worst = 0.0;
  for (std::size_t i = 0; i < a.particles.x.size(); ++i) {
    worst = std::max(worst, std::abs(a.particles.x[i] - b.particles.x[i]));
    worst = std::max(worst, std::abs(a.particles.v[i] - b.particles.v[i]) / 60);
  }
  return worst;
}

}  // namespace

TEST(BlockJacobi, DiagonalBlocksAreTheDiagonalOfTheSystemMatrix) {
  auto w = worldOf(clothScene(1e-10, -1.0));
  ParticleSystem& ps = w->particles;
  // Stretch some springs, compress others, tilt every one out of the axes (u has all three
  // components; the transverse term is on for some and clamped for others), and move them.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> d(-0.06, 0.06);
  for (std::size_t i = 0; i < ps.count(); ++i)
    for (int c = 0; c < 3; ++c) {
      ps.x[3 * i + static_cast<std::size_t>(c)] += d(rng);
      ps.v[3 * i + static_cast<std::size_t>(c)] = 10 * d(rng);
    }
  for (const double h : {1.0 / 60, 1e-3}) {
    ASSERT_TRUE(ps.prepareSystem(h));
    std::vector<double> blocks(6 * ps.count());
    ASSERT_TRUE(ps.systemDiagonal(blocks.data()));
    expectBlocksAreTheDiagonalOfA(ps, blocks);
    // And A is symmetric (what CG and the block form both assume).
    for (std::size_t j = 0; j < 3 * ps.count(); j += 5) {
      const std::vector<double> cj = column(ps, j);
      for (std::size_t k = 0; k < 3 * ps.count(); k += 3)
        EXPECT_NEAR(cj[k], column(ps, k)[j], 1e-12 * (1.0 + std::abs(cj[k])));
    }
  }
}

TEST(BlockJacobi, BlocksOfPressedParticlesInvertTheFilteredBlock) {
  // A cloth lying on the ground: after a step its particles are pressed against the plane,
  // and the filter removes their normal component. The block of such a particle must then
  // be that of S A S on the surface (its inverse after the filter is (S B S)⁺).
  auto w = worldOf(clothScene(1e-10, 0.0));
  ParticleSystem& ps = w->particles;
  w->step(1.0 / 60);
  w->step(1.0 / 60);
  std::size_t pressed = 0;
  for (std::size_t i = 0; i < ps.count(); ++i) pressed += ps.resting[i] && ps.pressed[i];
  ASSERT_GT(pressed, 10u);
  ASSERT_TRUE(ps.prepareSystem(1.0 / 60));
  std::vector<double> blocks(6 * ps.count());
  ASSERT_TRUE(ps.systemDiagonal(blocks.data()));
  for (std::size_t i = 0; i < ps.count(); ++i) {
    if (!(ps.resting[i] && ps.pressed[i])) continue;
    // S A S e_k restricted to particle i, for tangent directions k (the plane's normal is y):
    // the block entries off the normal must match; the normal row and column are decoupled.
    for (const std::size_t c : {std::size_t{0}, std::size_t{2}}) {
      std::vector<double> col = column(ps, 3 * i + c);
      ps.filter(col.data());
      const double* b = &blocks[6 * i];
      EXPECT_NEAR(c == 0 ? b[0] : b[2], col[3 * i + c], 1e-12 * std::abs(col[3 * i + c]));
      EXPECT_NEAR(b[4], col[3 * i + (2 - c)], 1e-12 * std::abs(b[0]));  // xz
      EXPECT_NEAR(c == 0 ? b[3] : b[5], 0.0, 1e-6 * b[1]);              // xy, yz: decoupled
    }
    EXPECT_GT(blocks[6 * i + 1], 0.0);  // the normal entry stays positive (invertible)
  }
}

TEST(BlockJacobi, ConvergesToTheSameStepsAsTheMassDiagonal) {
  // At a tight tolerance the preconditioner cannot change the answer, only the iterations:
  // a pinned cloth swinging under gravity (stretched, damped) and a cloth dropped onto the
  // ground (contacts made and pressed particles filtered) follow the same trajectories.
  for (const double y : {-1.0, 0.05}) {
    auto a = worldOf(clothScene(1e-13, y));
    auto b = worldOf(clothScene(1e-13, y));
    implicitOf(*a).setPreconditioner(Pre::Mass);
    implicitOf(*b).setPreconditioner(Pre::BlockJacobi);
    double worst = 0.0;
    for (int k = 0; k < 60; ++k) worst = std::max(worst, stepBoth(*a, *b));
    EXPECT_LT(worst, 1e-9) << "y " << y;
    EXPECT_EQ(implicitOf(*a).cgUnconverged(), 0) << y;
    EXPECT_EQ(implicitOf(*b).cgUnconverged(), 0) << y;
    EXPECT_EQ(implicitOf(*b).cgBlockJacobiSolves(), 60) << y;
    // The pinned, stretched cloth: fewer iterations. (In free fall the mass diagonal is exact:
    // a uniform Δv does not strain the springs, so it takes one iteration.)
    if (y < 0) {
      EXPECT_LT(implicitOf(*b).cgIterations(), implicitOf(*a).cgIterations());
    }
  }
}

TEST(Multilevel, ConvergesToTheSameStepsAsTheMassDiagonal) {
  // Aggregation levels added to block Jacobi (a 32 × 32 cloth: two coarse levels, the last
  // solved exactly): at a tight tolerance the same trajectories, pinned and swinging or
  // dropped onto the ground (pressed particles filtered).
  for (const double y : {-1.0, 0.05}) {
    auto a = worldOf(clothScene(1e-13, y, 32));
    auto b = worldOf(clothScene(1e-13, y, 32));
    implicitOf(*a).setPreconditioner(Pre::Mass);
    implicitOf(*b).setPreconditioner(Pre::Multilevel);
    double worst = 0.0;
    for (int k = 0; k < 30; ++k) worst = std::max(worst, stepBoth(*a, *b));
    EXPECT_LT(worst, 1e-9) << "y " << y;
    EXPECT_EQ(implicitOf(*b).cgUnconverged(), 0) << y;
    EXPECT_EQ(implicitOf(*b).levelSizes().size(), 2u) << y;
  }
}

TEST(Multilevel, AKeptHierarchyStepsAsAFreshOneAndIsRebuiltWhenThePinsChange) {
  // The aggregates and the merged coarse edges are kept from step to step while A's graph and
  // the pins stay the same; only the values are summed again. At a loose tolerance (where the
  // preconditioner shapes every iterate) a world that kept its hierarchy for 5 steps takes the
  // same next step, bit for bit, as a fresh world given its state; and after a particle is
  // pinned, too (the kept hierarchy, with that particle in an aggregate, would not).
  auto a = worldOf(clothScene(1e-2, -1.0, 32));
  implicitOf(*a).setWarmStart(false);
  for (int k = 0; k < 5; ++k) a->step(1.0 / 60);
  for (const bool pin : {false, true}) {
    if (pin) a->particles.invMass[500] = 0.0;
    auto b = worldOf(clothScene(1e-2, -1.0, 32));
    implicitOf(*b).setWarmStart(false);
    b->particles.x = a->particles.x;
    b->particles.v = a->particles.v;
    b->particles.invMass = a->particles.invMass;
    a->step(1.0 / 60);
    b->step(1.0 / 60);
    EXPECT_EQ(a->particles.x, b->particles.x) << "pin " << pin;
    EXPECT_EQ(a->particles.v, b->particles.v) << "pin " << pin;
    EXPECT_EQ(implicitOf(*a).levelSizes(), implicitOf(*b).levelSizes()) << "pin " << pin;
  }
}

TEST(Multilevel, NeedsFewerIterationsThanBlockJacobiAtTheScenesTolerance) {
  // What it is for: CG to 1e-4 on a large stiff cloth (64 × 64), where block Jacobi's iterations
  // grow with the grid. (Not at 1e-13: there its larger spread of eigenvalues makes it slower than
  // block Jacobi alone; see implicit_euler.cpp.)
  auto b = worldOf(clothScene(1e-4, -1.0, 64));
  auto c = worldOf(clothScene(1e-4, -1.0, 64));
  implicitOf(*b).setPreconditioner(Pre::Multilevel);
  implicitOf(*c).setPreconditioner(Pre::BlockJacobi);
  for (int k = 0; k < 30; ++k) {
    b->step(1.0 / 60);
    c->step(1.0 / 60);
  }
  std::printf("    CG iterations in 30 steps: block Jacobi %lld, multilevel %lld\n",
              implicitOf(*c).cgIterations(), implicitOf(*b).cgIterations());
  EXPECT_LT(1.4 * static_cast<double>(implicitOf(*b).cgIterations()),
            static_cast<double>(implicitOf(*c).cgIterations()));
}

TEST(WarmStart, ConvergesToTheSameStepsAsAColdStart) {
  // The last step's Δv as the first guess, filtered by this step's constraints: particles that
  // land on the ground lose the normal component of their stale Δv, pinned ones keep 0. At a
  // tight tolerance the trajectory is the cold start's.
  for (const double y : {-1.0, 0.05})
    for (const Pre pre : {Pre::Mass, Pre::BlockJacobi, Pre::Multilevel}) {
      auto a = worldOf(clothScene(1e-13, y));
      auto b = worldOf(clothScene(1e-13, y));
      implicitOf(*a).setPreconditioner(pre);
      implicitOf(*b).setPreconditioner(pre);
      implicitOf(*a).setWarmStart(false);
      implicitOf(*b).setWarmStart(true);
      double worst = 0.0;
      for (int k = 0; k < 60; ++k) {
        worst = std::max(worst, stepBoth(*a, *b));
        for (std::size_t i = 0; i < b->particles.count(); ++i)
          if (b->particles.invMass[i] == 0.0) {
            for (int c = 0; c < 3; ++c)
              ASSERT_EQ(b->particles.v[3 * i + static_cast<std::size_t>(c)], 0.0);
          }
      }
      EXPECT_LT(worst, 1e-9) << "y " << y;
      EXPECT_EQ(implicitOf(*b).cgUnconverged(), 0) << y;
    }
}
