// test_implicit_precond.cpp — the preconditioners and the warm start of implicit-euler's
// conjugate gradients (solvers/implicit_euler.cpp). A preconditioner changes how fast CG
// converges, never what it converges to: the block-Jacobi blocks are A's 3×3 diagonal blocks
// (checked against A·e_k from the system product on a small stretched, pinned, damped cloth,
// and, for particles pressed against a collider, against the filtered S A S), and at a tight
// tolerance every preconditioner (block Jacobi, multilevel) and the warm start give the same
// trajectory as the mass diagonal — pinned, free and on the ground, while contacts come and go;
// at the scenes' CG 1e-4 the multilevel one needs fewer iterations than block Jacobi. The
// hybrid and v-cycle preconditioners (multilevel_preconditioner.h) are symmetric positive
// definite on the free directions, with pins and contacts; CG with them solves a step's system
// to a dense Eigen solve's answer, in fewer iterations than the additive multilevel one.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <sstream>
#include <vector>

#include "sim/particle_system.h"
#include "sim/world.h"
#include "solvers/fast/block_apply.h"
#include "solvers/fast/block_sweep.h"
#include "solvers/implicit_euler.h"
#include "solvers/multilevel_preconditioner.h"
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

TEST(WarmStart, TheProjectedGuessConvergesToTheSameStepsAsAColdStart) {
  // Where the preconditioner has coarse levels (a 16 × 16 cloth: 256 particles), the guess is
  // the A-optimal combination of the last two Δv (implicit_euler.h), filtered: at a tight
  // tolerance the trajectory is still the cold start's, pinned particles keep v = 0, and the
  // particles on the ground do not sink into it.
  for (const double y : {-1.0, 0.05})
    for (const Pre pre : {Pre::Multilevel, Pre::Hybrid, Pre::VCycle}) {
      auto a = worldOf(clothScene(1e-13, y, 16));
      auto b = worldOf(clothScene(1e-13, y, 16));
      implicitOf(*a).setPreconditioner(pre);
      implicitOf(*b).setPreconditioner(pre);
      implicitOf(*a).setWarmStart(false);
      double worst = 0.0;
      for (int k = 0; k < 60; ++k) {
        worst = std::max(worst, stepBoth(*a, *b));
        for (std::size_t i = 0; i < b->particles.count(); ++i) {
          if (b->particles.invMass[i] == 0.0) {
            for (int c = 0; c < 3; ++c)
              ASSERT_EQ(b->particles.v[3 * i + static_cast<std::size_t>(c)], 0.0);
          }
          if (y >= 0) {
            ASSERT_GT(b->particles.x[3 * i + 1], -1e-9) << "particle " << i;
          }
        }
      }
      if (y < 0) {  // (lying on the ground, every particle is filtered: v-cycle has no levels)
        EXPECT_FALSE(implicitOf(*b).levelSizes().empty()) << static_cast<int>(pre);
      }
      EXPECT_LT(worst, 1e-9) << "y " << y << " preconditioner " << static_cast<int>(pre);
      EXPECT_EQ(implicitOf(*b).cgUnconverged(), 0) << y;
    }
}

TEST(WarmStart, TheProjectedGuessSavesMoreIterationsThanTheExtrapolation) {
  // What it is for: at a loose tolerance (1e-2, the benchmark's) on a large cloth (64 × 64,
  // hybrid), consecutive steps' Δv span most of the next one: CG from the projection needs
  // less than 69 % of a cold start's iterations, counting the product the projection adds per
  // step as one (the extrapolation 2 Δv(n-1) - Δv(n-2) alone needs 74 % here).
  auto cold = worldOf(clothScene(1e-2, -1.0, 64));
  auto warm = worldOf(clothScene(1e-2, -1.0, 64));
  implicitOf(*cold).setWarmStart(false);
  constexpr int kSteps = 60;
  for (int k = 0; k < kSteps; ++k) {
    cold->step(1.0 / 60);
    warm->step(1.0 / 60);
  }
  const double c = static_cast<double>(implicitOf(*cold).cgIterations());
  const double w = static_cast<double>(implicitOf(*warm).cgIterations()) + kSteps;
  std::printf("    CG iterations in %d steps: cold %.0f, projected warm start %.0f (+1/step)\n",
              kSteps, c, w);
  EXPECT_LT(w, 0.69 * c);
}

namespace {

// A cloth world after `steps` steps, its system linearised for one more (the step matrix of
// the next step, its filter with that step's pins and contacts): pinned at its corners (y < 0),
// or standing tilted on the ground (y >= 0), its lower edge on it, so that it lands on it
// from that edge on.
std::unique_ptr<World> linearisedCloth(double y, int nu, int steps) {
  std::string text = clothScene(1e-6, y, nu);
  if (y >= 0) {
    const auto at = text.find("origin = [-0.5, ");
    text.replace(at, text.find('\n', at) - at, "origin = [-0.5, 0.0, 0.5]");
    text.replace(text.find("v = [0.0, 0.0, -1.0]"), 20, "v = [0.0, 0.6, -0.8]");
  }
  auto w = worldOf(text);
  for (int k = 0; k < steps; ++k) w->step(1.0 / 60);
  EXPECT_TRUE(w->particles.prepareSystem(1.0 / 60));
  return w;
}

// z = the preconditioner as implicit-euler applies it, S P S r (hybrid: the levels' block
// Jacobi plus the coarse V-cycle; v-cycle: the whole V-cycle).
struct Applied {
  ParticleSystem& ps;
  Pre pre;
  MultilevelPreconditioner levels;
  Applied(ParticleSystem& p, Pre which) : ps(p), pre(which) {
    levels.setCycle(pre == Pre::Hybrid ? MultilevelPreconditioner::Cycle::Hybrid
                                       : MultilevelPreconditioner::Cycle::VCycle);
    EXPECT_TRUE(levels.prepare(ps));
  }
  std::vector<double> operator()(std::vector<double> r) const {
    ps.filter(r.data());
    std::vector<double> z(r.size(), 0.0);
    if (pre == Pre::Hybrid) {
      levels.applyBlockJacobi(r.data(), z.data());
      levels.addCorrection(r.data(), z.data());
    } else {
      levels.applyVCycle(r.data(), z.data());
    }
    ps.filter(z.data());
    return z;
  }
};

double dotOf(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

std::vector<double> randomVector(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> v(n);
  for (double& x : v) x = u(rng);
  return v;
}

// How many particles the filter changes beyond the pins (pressed against the ground).
std::size_t pressedCount(const ParticleSystem& ps) {
  std::vector<double> ones(3 * ps.count(), 1.0);
  ps.filter(ones.data());
  std::size_t n = 0;
  for (std::size_t i = 0; i < ps.count(); ++i)
    n += ps.invMass[i] != 0.0 &&
         (ones[3 * i] != 1.0 || ones[3 * i + 1] != 1.0 || ones[3 * i + 2] != 1.0);
  return n;
}

}  // namespace

TEST(VCycle, HybridAndVCycleAreSymmetricPositiveDefinite) {
  // xᵀ P y = yᵀ P x and xᵀ P x > 0 on random vectors of the free directions, for a pinned
  // swinging cloth and for one lying partly on the ground (pressed particles filtered: the
  // v-cycle leaves them out of its coarse levels). A Gauss–Seidel sweep whose backward half
  // were not the adjoint of the forward one (e.g. both forward) would fail the symmetry by
  // far more than rounding.
  for (const double y : {-1.0, 0.0}) {
    auto w = linearisedCloth(y, 24, y < 0 ? 10 : 12);
    if (y >= 0) {
      ASSERT_GT(pressedCount(w->particles), 20u);
    }
    for (const Pre pre : {Pre::Hybrid, Pre::VCycle}) {
      const Applied apply(w->particles, pre);
      for (unsigned k = 0; k < 5; ++k) {
        std::vector<double> x = randomVector(3 * w->particles.count(), 2 * k + 1);
        std::vector<double> yv = randomVector(3 * w->particles.count(), 2 * k + 2);
        w->particles.filter(x.data());
        w->particles.filter(yv.data());
        const std::vector<double> px = apply(x), py = apply(yv);
        const double xpy = dotOf(x, py), ypx = dotOf(yv, px);
        EXPECT_NEAR(xpy, ypx, 1e-12 * std::sqrt(dotOf(x, px) * dotOf(yv, py)))
            << "y " << y << " pre " << static_cast<int>(pre);
        EXPECT_GT(dotOf(x, px), 0.0) << "y " << y << " pre " << static_cast<int>(pre);
      }
    }
  }
}

TEST(VCycle, FastApplyAndSweepsHaveTheBitsOfThePlainOnes) {
  // applyHybrid (implicit-euler's hybrid: one pass over the particles, fast/block_apply.h)
  // against the plain applyBlockJacobi then addCorrection, with the coarse sweeps in AVX2
  // (fast/block_sweep.h) or plain, and the v-cycle with either sweeps; and the restriction P1ᵀ
  // r (summed per aggregate over its members) against the scatter in particle order from 0:
  // bit for bit, on a pinned swinging cloth and one partly on the ground.
  const auto same = [](const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
  };
  const auto plain = [](bool on) {
    fast::usePortableBlockApply(on);
    fast::usePortableBlockSweeps(on);
  };
  for (const double y : {-1.0, 0.0}) {
    auto w = linearisedCloth(y, 24, y < 0 ? 10 : 12);
    const Applied hybrid(w->particles, Pre::Hybrid), vcycle(w->particles, Pre::VCycle);
    const std::vector<double> r = randomVector(3 * w->particles.count(), 7);
    std::vector<double> expected(r.size(), 0.0), expectedV(r.size(), 0.0), z(r.size());
    plain(true);
    hybrid.levels.applyBlockJacobi(r.data(), expected.data());
    hybrid.levels.addCorrection(r.data(), expected.data());
    vcycle.levels.applyVCycle(r.data(), expectedV.data());
    for (const bool portableApply : {false, true})
      for (const bool portableSweeps : {false, true}) {
        fast::usePortableBlockApply(portableApply);
        fast::usePortableBlockSweeps(portableSweeps);
        std::fill(z.begin(), z.end(), 0.0);
        hybrid.levels.applyHybrid(r.data(), z.data());
        EXPECT_TRUE(same(z, expected))
            << "y " << y << " plain apply " << portableApply << " plain sweeps " << portableSweeps;
        vcycle.levels.applyVCycle(r.data(), z.data());
        EXPECT_TRUE(same(z, expectedV)) << "y " << y << " plain sweeps " << portableSweeps;
      }
    plain(false);
    const std::vector<std::int32_t>& agg = hybrid.levels.firstAggregates();
    std::vector<double> scattered(3 * hybrid.levels.levelSizes().front(), 0.0);
    for (std::size_t i = 0; i < agg.size(); ++i)
      for (std::size_t c = 0; agg[i] >= 0 && c < 3; ++c)
        scattered[3 * static_cast<std::size_t>(agg[i]) + c] += r[3 * i + c];
    EXPECT_TRUE(same(hybrid.levels.firstRestriction(r.data()), scattered)) << "y " << y;
  }
}

TEST(VCycle, CgSolvesTheStepSystemToTheDenseSolution) {
  // A Δv = S b on a 12 × 12 cloth lying partly on the ground: A = S A S + (I - S) assembled
  // densely from the system product, solved by Eigen's LDLT; preconditioned CG (B&W 1998,
  // section 5.3) with either preconditioner reaches 1e-12 and the same Δv.
  auto w = linearisedCloth(0.0, 12, 12);
  ParticleSystem& ps = w->particles;
  ASSERT_GT(pressedCount(ps), 5u);
  const std::size_t n3 = 3 * ps.count();
  const auto product = [&](std::vector<double> p) {
    ps.filter(p.data());
    std::vector<double> out(n3);
    ps.systemProduct(p.data(), out.data());
    ps.filter(out.data());
    return out;
  };
  Eigen::MatrixXd dense(n3, n3);
  for (std::size_t k = 0; k < n3; ++k) {
    std::vector<double> e(n3, 0.0), f(n3, 0.0);
    e[k] = 1.0;
    f[k] = 1.0;
    ps.filter(f.data());
    const std::vector<double> col = product(e);
    for (std::size_t i = 0; i < n3; ++i)
      dense(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) =
          col[i] + (i == k ? 1.0 - f[k] : 0.0);
  }
  std::vector<double> b = randomVector(n3, 7);
  ps.filter(b.data());
  const Eigen::VectorXd exact = dense.ldlt().solve(
      Eigen::Map<const Eigen::VectorXd>(b.data(), static_cast<Eigen::Index>(n3)));
  for (const Pre pre : {Pre::Hybrid, Pre::VCycle}) {
    const Applied apply(ps, pre);
    std::vector<double> x(n3, 0.0), r = b, z = apply(r), p = z;
    double rz = dotOf(r, z);
    int it = 0;
    while (std::sqrt(dotOf(r, r)) > 1e-12 * std::sqrt(dotOf(b, b)) && it < 500) {
      const std::vector<double> q = product(p);
      const double alpha = rz / dotOf(p, q);
      for (std::size_t i = 0; i < n3; ++i) x[i] += alpha * p[i], r[i] -= alpha * q[i];
      z = apply(r);
      const double rzNew = dotOf(r, z);
      for (std::size_t i = 0; i < n3; ++i) p[i] = z[i] + rzNew / rz * p[i];
      rz = rzNew;
      ++it;
    }
    EXPECT_LT(it, 500) << static_cast<int>(pre);
    double worst = 0.0, scale = 0.0;
    for (std::size_t i = 0; i < n3; ++i) {
      worst = std::max(worst, std::abs(x[i] - exact(static_cast<Eigen::Index>(i))));
      scale = std::max(scale, std::abs(exact(static_cast<Eigen::Index>(i))));
    }
    EXPECT_LT(worst, 1e-9 * scale) << static_cast<int>(pre) << " after " << it << " iterations";
  }
}

TEST(VCycle, ConvergesToTheSameStepsAsTheMassDiagonal) {
  // The trajectories of Multilevel's test, pinned and swinging or dropped onto the ground, with
  // contacts coming and going (the v-cycle's coarse levels are rebuilt as they change).
  for (const double y : {-1.0, 0.05})
    for (const Pre pre : {Pre::Hybrid, Pre::VCycle}) {
      auto a = worldOf(clothScene(1e-13, y, 32));
      auto b = worldOf(clothScene(1e-13, y, 32));
      implicitOf(*a).setPreconditioner(Pre::Mass);
      implicitOf(*b).setPreconditioner(pre);
      double worst = 0.0;
      for (int k = 0; k < 30; ++k) worst = std::max(worst, stepBoth(*a, *b));
      EXPECT_LT(worst, 1e-9) << "y " << y;
      EXPECT_EQ(implicitOf(*b).cgUnconverged(), 0) << y;
      // (On the ground every particle ends up pressed: the v-cycle then has no coarse level
      // and the step falls back to block Jacobi.)
      if (y < 0 || pre == Pre::Hybrid) {
        EXPECT_EQ(implicitOf(*b).levelSizes().size(), 2u) << y;
      }
    }
}

TEST(VCycle, NeedFewerIterationsThanTheAdditiveLevelsAndBlockJacobi) {
  // On the 64 × 64 cloth at CG 1e-4: the V-cycle over the coarse levels (hybrid) needs fewer
  // iterations than the same levels added (multilevel), and the V-cycle from the particles
  // (v-cycle) fewer than half of block Jacobi's.
  int iterations[4] = {};
  const Pre pres[4] = {Pre::BlockJacobi, Pre::Multilevel, Pre::Hybrid, Pre::VCycle};
  for (int k = 0; k < 4; ++k) {
    auto w = worldOf(clothScene(1e-4, -1.0, 64));
    implicitOf(*w).setPreconditioner(pres[k]);
    for (int s = 0; s < 30; ++s) w->step(1.0 / 60);
    iterations[k] = static_cast<int>(implicitOf(*w).cgIterations());
    EXPECT_EQ(implicitOf(*w).cgUnconverged(), 0) << k;
  }
  std::printf(
      "    CG iterations in 30 steps: block Jacobi %d, multilevel %d, hybrid %d, v-cycle %d\n",
      iterations[0], iterations[1], iterations[2], iterations[3]);
  EXPECT_LT(1.2 * iterations[2], iterations[1]);
  EXPECT_LT(2 * iterations[3], iterations[0]);
  EXPECT_LT(iterations[3], iterations[2]);
}
