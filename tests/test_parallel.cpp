// The simulation on several threads (core/thread_pool.h, core/parallel.h) gives the same
// bits as on one: the pool covers every index exactly once, reductions use fixed chunks,
// exceptions come back as a sequential run would throw them, World states and traces are
// identical for 1, 2 and 3 threads (3 catches results that depend on where ranges are cut),
// and the parallel spring gather and attraction tiles equal the plain one-thread loops.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/parallel.h"
#include "sim/fast/spring_padded_product.h"
#include "sim/forces/attraction.h"
#include "sim/forces/spring.h"
#include "sim/particle_system.h"
#include "sim/random.h"
#include "test_helpers.h"

using namespace partsim;

namespace {

// Restores one thread and no grain override when a test ends.
struct ThreadsGuard {
  ThreadsGuard(int threads, std::size_t grain = 0) {
    parallel::setThreads(threads);
    parallel::setGrainOverride(grain);
  }
  ~ThreadsGuard() {
    parallel::setThreads(1);
    parallel::setGrainOverride(0);
  }
};

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// --- the pool and the loops -----------------------------------------------------------------

TEST(ThreadPool, RunsEveryPartExactlyOnce) {
  for (int threads : {1, 2, 3, 8}) {
    ThreadPool pool(threads);
    for (int parts = 0; parts <= 4 * threads + 1; ++parts) {
      for (int rep = 0; rep < 50; ++rep) {  // back to back: workers spinning and waking
        std::vector<std::atomic<int>> hits(static_cast<std::size_t>(std::max(parts, 1)));
        auto fn = [&](int k) { hits[static_cast<std::size_t>(k)].fetch_add(1); };
        pool.run(parts, PartFn(fn));
        for (int k = 0; k < parts; ++k)
          ASSERT_EQ(hits[static_cast<std::size_t>(k)].load(), 1)
              << "threads " << threads << " parts " << parts << " part " << k;
      }
    }
  }
}

TEST(Parallel, ForRangeCoversEveryIndexOnceInContiguousRanges) {
  for (int threads : {1, 2, 3, 7}) {
    ThreadsGuard guard(threads);
    for (std::size_t n : {0u, 1u, 2u, 3u, 5u, 7u, 100u, 1001u, 65537u}) {
      for (std::size_t grain : {1u, 3u, 64u, 100000u}) {
        std::vector<int> hits(n, 0);
        std::atomic<int> calls{0};
        parallel::forRange(n, grain, [&](std::size_t b, std::size_t e) {
          ASSERT_LT(b, e);  // never an empty range
          ASSERT_LE(e, n);
          for (std::size_t i = b; i < e; ++i) ++hits[i];  // disjoint ranges: no race
          calls.fetch_add(1);
        });
        for (std::size_t i = 0; i < n; ++i)
          ASSERT_EQ(hits[i], 1) << "threads " << threads << " n " << n << " grain " << grain;
        // Ranges at least `grain` long, at most 4 per thread; one range on one thread.
        const std::size_t most = threads == 1 ? 1 : 4 * static_cast<std::size_t>(threads);
        const std::size_t expected =
            n == 0 ? 0 : std::max<std::size_t>(1, std::min<std::size_t>(most, n / grain));
        EXPECT_EQ(static_cast<std::size_t>(calls.load()), expected);
      }
    }
  }
}

TEST(Parallel, NestedLoopsRunInlineAndStillCoverEverything) {
  ThreadsGuard guard(3, 1);
  const std::size_t n = 40, m = 50;
  std::vector<int> hits(n * m, 0);
  parallel::forRange(n, 1, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i)
      parallel::forRange(m, 1, [&](std::size_t c, std::size_t d) {
        for (std::size_t j = c; j < d; ++j) ++hits[i * m + j];
      });
  });
  for (int h : hits) ASSERT_EQ(h, 1);
}

// An exception from a worker is rethrown by the caller; with several failing items the one
// reported is the first a sequential loop meets, whichever thread got there first.
TEST(Parallel, ExceptionsPropagateAsTheSequentialLoopWouldThrowThem) {
  const std::size_t n = 10000;
  const auto failing = [](std::size_t i) { return i == 6001 || i == 9000 || i == 7777; };
  for (int threads : {1, 2, 3}) {
    ThreadsGuard guard(threads);
    for (int rep = 0; rep < 20; ++rep) {
      std::string what;
      try {
        parallel::forRange(n, 16, [&](std::size_t b, std::size_t e) {
          for (std::size_t i = b; i < e; ++i)
            if (failing(i)) throw UnstableError("item " + std::to_string(i));
        });
      } catch (const UnstableError& e) {
        what = e.what();
      }
      EXPECT_EQ(what, "item 6001") << "threads " << threads;
    }
    // The pool is still usable afterwards.
    std::vector<int> hits(n, 0);
    parallel::forRange(n, 16, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) ++hits[i];
    });
    EXPECT_EQ(std::accumulate(hits.begin(), hits.end(), 0), static_cast<int>(n));
  }
}

TEST(Parallel, SumIsTheFixedChunkSumForEveryThreadCount) {
  Pcg32 rng(42, 1);
  const std::size_t n = 100003, chunk = 4096;
  std::vector<double> a(n);
  for (double& x : a) x = rng.symmetric() * std::pow(10.0, 8 * rng.uniform() - 4);
  // Independent path: chunk sums from 0 in index order, added in chunk order.
  double expected = 0.0;
  for (std::size_t c = 0; c * chunk < n; ++c) {
    double s = 0.0;
    for (std::size_t i = c * chunk; i < std::min(n, (c + 1) * chunk); ++i) s += a[i];
    expected = c == 0 ? s : expected + s;
  }
  for (int threads : {1, 2, 3, 5}) {
    for (std::size_t grain : {0u, 1u}) {
      ThreadsGuard guard(threads, grain);
      const double s = parallel::sum(n, chunk, [&](std::size_t b, std::size_t e) {
        double t = 0.0;
        for (std::size_t i = b; i < e; ++i) t += a[i];
        return t;
      });
      EXPECT_EQ(std::memcmp(&s, &expected, sizeof s), 0)
          << "threads " << threads << ": " << s << " vs " << expected;
    }
  }
}

TEST(Parallel, FindFirstAndCountsMatchTheSequentialScan) {
  const std::size_t n = 50000;
  std::vector<std::uint8_t> flag(n, 0);
  for (std::size_t i : {31000u, 12345u, 49999u}) flag[i] = 1;
  for (int threads : {1, 2, 3}) {
    ThreadsGuard guard(threads, 7);
    EXPECT_EQ(parallel::findFirst(n, 1, [&](std::size_t i) { return flag[i] != 0; }), 12345u);
    EXPECT_EQ(parallel::findFirst(n, 1, [](std::size_t) { return false; }), n);
    EXPECT_EQ(parallel::findFirst(0, 1, [](std::size_t) { return true; }), 0u);
    const auto count = parallel::sumCounts<std::size_t>(n, 1, [&](std::size_t b, std::size_t e) {
      std::size_t c = 0;
      for (std::size_t i = b; i < e; ++i) c += flag[i];
      return c;
    });
    EXPECT_EQ(count, 3u);
  }
}

// --- forces against the plain one-thread loops (independent paths) -----------------------------

ParticleSystem randomParticles(std::size_t n, std::uint64_t seed) {
  ParticleSystem ps;
  Pcg32 rng(seed, 3);
  for (std::size_t i = 0; i < n; ++i) {
    ParticleInit p;
    for (int k = 0; k < 3; ++k) {
      p.x[k] = rng.symmetric();
      p.v[k] = rng.symmetric();
    }
    p.mass = 0.5 + rng.uniform();
    ps.add(p);
  }
  return ps;
}

TEST(Parallel, AttractionTilesEqualThePlainPairLoopBitForBit) {
  const double k = 0.3, soft = 0.01;
  for (std::size_t n : {97u, 300u}) {  // blocks of 32: a partial last block, and many
    ParticleSystem ps = randomParticles(n, 5);
    ps.x[3 * 7] = ps.x[3 * 8], ps.x[3 * 7 + 1] = ps.x[3 * 8 + 1], ps.x[3 * 7 + 2] = ps.x[3 * 8 + 2];
    // The loop of the lectures, written out here: f_p -= s l, f_q += s l for p < q.
    std::vector<double> expected(3 * n, 0.0);
    for (std::size_t p = 0; p < n; ++p)
      for (std::size_t q = p + 1; q < n; ++q) {
        double l[3], r2 = soft * soft;
        for (int c = 0; c < 3; ++c) l[c] = ps.x[3 * p + c] - ps.x[3 * q + c];
        r2 = l[0] * l[0] + l[1] * l[1] + l[2] * l[2] + r2;
        const double s = k * ps.mass[p] * ps.mass[q] / (r2 * std::sqrt(r2));
        for (int c = 0; c < 3; ++c) {
          expected[3 * p + c] -= s * l[c];
          expected[3 * q + c] += s * l[c];
        }
      }
    Attraction force(k, soft);
    for (int threads : {1, 2, 3}) {
      ThreadsGuard guard(threads);
      std::fill(ps.f.begin(), ps.f.end(), 0.0);
      force.apply(ps);
      EXPECT_TRUE(sameBits(ps.f, expected)) << "n " << n << " threads " << threads;
    }
  }
}

TEST(Parallel, SpringGatherEqualsThePlainScatterLoopBitForBit) {
  const std::size_t n = 3000;
  ParticleSystem ps = randomParticles(n, 9);
  Pcg32 rng(9, 4);
  std::vector<SpringDef> defs;
  for (std::size_t j = 0; j < 4 * n; ++j) {  // random pairs, some particles with many springs
    SpringDef s;
    s.a = rng.next() % n;
    s.b = j % 5 == 0 ? (s.a + 1) % n : rng.next() % n;
    s.ks = 10 + 100 * rng.uniform();
    s.kd = rng.uniform();
    s.rest = rng.uniform();
    defs.push_back(s);
  }
  defs[10].b = defs[10].a;  // a degenerate spring (|l| = 0): no force, no Jacobian
  // The scatter loop, written out here (spring.h): f_a += f, f_b -= f, in spring order.
  std::vector<double> expected(3 * n, 0.0);
  for (const SpringDef& s : defs) {
    double l[3], ld[3];
    for (int c = 0; c < 3; ++c) {
      l[c] = ps.x[3 * s.a + c] - ps.x[3 * s.b + c];
      ld[c] = ps.v[3 * s.a + c] - ps.v[3 * s.b + c];
    }
    const double len = std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
    if (len < 1e-12) continue;
    const double mag =
        s.ks * (len - s.rest) + s.kd * (ld[0] * l[0] + ld[1] * l[1] + ld[2] * l[2]) / len;
    for (int c = 0; c < 3; ++c) {
      const double fa = -mag * l[c] / len;
      expected[3 * s.a + c] += fa;
      expected[3 * s.b + c] -= fa;
    }
  }
  DampedSprings springs(defs);
  std::vector<double> jac1;
  for (int threads : {1, 2, 3}) {
    ThreadsGuard guard(threads);
    std::fill(ps.f.begin(), ps.f.end(), 0.0);
    springs.apply(ps);
    EXPECT_TRUE(sameBits(ps.f, expected)) << "threads " << threads;
    // The Jacobian products take the same path: identical for every thread count.
    std::vector<double> out(3 * n, 0.0);
    springs.addJacobianProducts(ps, ps.v.data(), ps.x.data(), out.data(),
                                Force::JacobianForm::Exact);
    if (threads == 1)
      jac1 = out;
    else
      EXPECT_TRUE(sameBits(out, jac1)) << "threads " << threads;
  }
}

// The cached system product of a spring force large enough to run over blocks of particles
// (DampedSprings::buildProductOrder: from 16384 springs; most of these join near neighbours, as a
// cloth's do, the rest any two particles, so both the blocks and the springs between them
// are used): the same bits on 1, 2 and 3 threads, and the operator of the matrix-free path,
// C (p_a - p_b) = -(h² K + h D)(p_a - p_b) in the symmetric form, to rounding.
TEST(Parallel, BlockedSystemProductIsTheJacobianOperatorOnEveryThreadCount) {
  const std::size_t n = 6000;
  ParticleSystem ps = randomParticles(n, 11);
  Pcg32 rng(11, 2);
  std::vector<SpringDef> defs;
  for (std::size_t j = 0; j < 20000; ++j) {
    SpringDef s;
    s.a = rng.next() % n;
    s.b = j % 10 == 0 ? rng.next() % n : std::min(n - 1, s.a + 1 + rng.next() % 40);
    s.ks = 10 + 100 * rng.uniform();
    s.kd = rng.uniform();
    s.rest = 0.5 * rng.uniform();
    defs.push_back(s);
  }
  DampedSprings springs(defs);
  const double h = 0.01;
  std::vector<double> p(3 * n), hp(3 * n), h2p(3 * n);
  for (std::size_t i = 0; i < 3 * n; ++i) {
    p[i] = rng.uniform() - 0.5;
    hp[i] = h * p[i];
    h2p[i] = h * h * p[i];
  }
  std::vector<double> expected(3 * n, 0.0);
  springs.addJacobianProducts(ps, h2p.data(), hp.data(), expected.data(),
                              Force::JacobianForm::Symmetric);
  double scale = 0.0;
  for (double& e : expected) e = -e, scale = std::max(scale, std::abs(e));
  ASSERT_GT(scale, 0.0);
  std::vector<double> one, onePadded;
  std::vector<double> p4(4 * n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) p4[4 * i + c] = p[3 * i + c];
  const auto worstError = [&](const std::vector<double>& out, std::size_t stride) {
    double worst = 0.0;
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(out[stride * i + c] - expected[3 * i + c]));
    return worst;
  };
  for (int threads : {1, 2, 3}) {
    ThreadsGuard guard(threads);
    springs.prepareImplicit(ps, h, nullptr);
    std::vector<double> out(3 * n, 0.0);
    springs.addSystemProduct(p.data(), out.data());
    EXPECT_LT(worstError(out, 3), 1e-12 * scale) << "threads " << threads;
    // The padded form (4 doubles a particle; AVX2 where the CPU has it, else plain C++): the
    // same operator, and the same bits from both copies.
    for (bool portable : {false, true}) {
      DampedSprings::usePortableProduct(portable);
      std::vector<double> out4(4 * n, 0.0);
      ASSERT_TRUE(springs.systemProductPadded());
      springs.addSystemProductPadded(p4.data(), out4.data());
      DampedSprings::usePortableProduct(false);
      EXPECT_LT(worstError(out4, 4), 1e-12 * scale) << "threads " << threads;
      if (onePadded.empty())
        onePadded = out4;
      else
        EXPECT_TRUE(sameBits(out4, onePadded)) << "threads " << threads << " portable " << portable;
    }
    if (threads == 1)
      one = out;
    else
      EXPECT_TRUE(sameBits(out, one)) << "threads " << threads;
  }
}

// fast::levelOrder: the padded product over the springs sorted by level gives the bits of the
// same product in spring order (each particle's additions keep their order), and a particle
// meets its springs in spring order. Springs in chains (k, k+1), fans from one particle and
// repeated pairs, so that levels really reorder; the reversed order must differ (the test sees
// a wrong order).
TEST(Parallel, LevelOrderedSpringProductHasTheBitsOfSpringOrder) {
  const std::size_t n = 400, count = 5000;
  Pcg32 rng(5, 3);
  std::vector<fast::SpringLinearisation> lin(count);
  std::vector<std::uint32_t> a(count), b(count);
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t kind = k % 4;
    a[k] = static_cast<std::uint32_t>(kind == 0 ? k % n : kind == 1 ? 7 : rng.next() % n);
    b[k] = static_cast<std::uint32_t>(kind == 3 && k > 0 ? a[k - 1]
                                                         : (a[k] + 1 + rng.next() % 60) % n);
    if (b[k] == a[k]) b[k] = static_cast<std::uint32_t>((a[k] + 1) % n);
    fast::SpringLinearisation& L = lin[k];
    for (double& u : L.u) u = rng.uniform() - 0.5;
    L.alpha = rng.uniform(), L.beta = 1e-3 * rng.uniform(), L.a = a[k], L.b = b[k];
  }
  std::vector<double> p4(4 * n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) p4[4 * i + c] = rng.uniform() - 0.5;
  const auto product = [&](const std::vector<fast::SpringLinearisation>& order) {
    std::vector<double> out4(4 * n, 0.0);
    fast::scatterSpringsPadded(order.data(), order.size(), p4.data(), out4.data());
    return out4;
  };
  const std::vector<std::uint32_t> rank = fast::levelOrder(a, b, n);
  std::vector<fast::SpringLinearisation> byLevel(count);
  std::vector<std::size_t> original(count);
  for (std::size_t k = 0; k < count; ++k) byLevel[rank[k]] = lin[k], original[rank[k]] = k;
  std::vector<std::size_t> latest(n, 0);  // per particle: 1 + its latest spring so far
  bool inSpringOrder = true, reordered = false;
  for (std::size_t s = 0; s < count; ++s) {
    const std::size_t k = original[s];
    reordered = reordered || k != s;
    for (const std::uint32_t i : {a[k], b[k]}) {
      inSpringOrder = inSpringOrder && latest[i] < k + 1;
      latest[i] = k + 1;
    }
  }
  EXPECT_TRUE(reordered);
  EXPECT_TRUE(inSpringOrder);
  for (bool portable : {false, true}) {
    DampedSprings::usePortableProduct(portable);
    const std::vector<double> expected = product(lin);
    EXPECT_TRUE(sameBits(product(byLevel), expected)) << "portable " << portable;
    EXPECT_FALSE(sameBits(product({lin.rbegin(), lin.rend()}), expected))
        << "portable " << portable;
  }
  DampedSprings::usePortableProduct(false);
}

// --- World states and traces --------------------------------------------------------------------

std::string bigScene(const std::string& integrator, long long count, const std::string& extra) {
  return "[scene]\nname = \"big\"\nseed = 4\nduration = 0.1\n[solver]\nintegrator = \"" +
         integrator + "\"\ndt = 0.004\n[[particles]]\ncount = " + std::to_string(count) +
         "\nmin = [-1.0, 0.0, -1.0]\nmax = [1.0, 2.0, 1.0]\nvelocity_jitter = 3.0\nmass = 0.01\n"
         "[[force]]\ntype = \"gravity\"\n[[force]]\ntype = \"drag\"\nk = 0.02\n"
         "[[collider]]\ntype = \"plane\"\nrestitution = 0.5\nfriction = 0.3\n"
         "[[collider]]\ntype = \"sphere\"\ncenter = [0.0, 0.4, 0.0]\nradius = 0.5\n"
         "restitution = 0.3\nfriction = 0.2\n" +
         extra;
}

struct State {
  std::vector<double> x, v;
  double energy = 0.0;
};

State runWorld(const std::string& text, int threads, std::size_t grain, int steps) {
  ThreadsGuard guard(threads, grain);
  auto world = testutil::worldOf(text);
  for (int s = 0; s < steps; ++s) world->step(0.004);
  world->checkStable();
  return {world->particles.x, world->particles.v, world->energy()};
}

// Above every grain (13000 particles: 3 ranges of the 4096-particle grain), so the parallel
// paths run with their default cuts.
TEST(ParallelWorld, StatesAreBitIdenticalForOneTwoAndThreeThreads) {
  const std::string fields =
      "[[force]]\ntype = \"vortex\"\ncenter = [0.0, 1.0, 0.0]\naxis = [0.0, 1.0, 0.0]\n"
      "strength = 0.5\ncore = 0.3\n[[force]]\ntype = \"wind\"\nvelocity = [1.0, 0.0, 0.0]\n"
      "k = 0.001\nturbulence = 0.5\nscale = 0.5\n";
  for (const std::string integrator :
       {"symplectic-euler", "rk4", "verlet", "midpoint", "euler", "dopri5", "implicit-euler"}) {
    const std::string text = bigScene(integrator, 13000, integrator == "rk4" ? fields : "");
    const State one = runWorld(text, 1, 0, 6);
    for (int threads : {2, 3}) {
      const State many = runWorld(text, threads, 0, 6);
      EXPECT_TRUE(sameBits(many.x, one.x)) << integrator << " x, threads " << threads;
      EXPECT_TRUE(sameBits(many.v, one.v)) << integrator << " v, threads " << threads;
      EXPECT_EQ(std::memcmp(&many.energy, &one.energy, sizeof(double)), 0) << integrator;
    }
  }
}

// A separable scene (per-particle forces only, one collider) is stepped in blocks of
// World::kBlock particles, runs of blocks on the pool (13002 particles: 102 blocks). Each
// block has its own time (the wind reads it), accumulators and integrator copy. Its result
// must not depend on the thread count or the cuts, and must equal the whole-system path:
// the same scene with a spring of ks = kd = 0 (it adds only zeros, but makes the system not
// separable, so World::step takes integrate() + collide() over all particles instead).
// The fused variant: gravity and drag only (ParticleSystem::fusedAccel) over a ground plane,
// with a layer of particles placed on it at rest, so that some blocks have resting contacts
// (their tiles take the force passes) and the others the fused loop.
std::string blockScene(const std::string& integrator, bool zeroSpring, bool fused = false) {
  return "[scene]\nname = \"blocks\"\nseed = 5\nduration = 0.1\n[solver]\nintegrator = \"" +
         integrator +
         "\"\ndt = 0.004\n[[particles]]\ncount = 13000\nmin = [-1.0, 0.0, -1.0]\n"
         "max = [1.0, 2.0, 1.0]\nvelocity_jitter = 3.0\nmass = 0.01\n"
         "[[particle]]\nposition = [0.0, 1.5, 0.0]\nvelocity = [0.3, 0.1, 0.2]\n"
         "[[particle]]\nposition = [0.1, 1.5, 0.0]\nvelocity = [-0.2, 0.4, 0.1]\n"
         "[[force]]\ntype = \"gravity\"\n[[force]]\ntype = \"drag\"\nk = 0.02\n" +
         (fused ? "[[particles]]\ncount = 500\nmin = [-1.0, 0.0, -1.0]\nmax = [1.0, 0.0, 1.0]\n"
                  "mass = 0.01\n[[collider]]\ntype = \"plane\"\nrestitution = 0.3\n"
                  "friction = 0.4\n"
                : "[[force]]\ntype = \"wind\"\nvelocity = [1.0, 0.0, 0.0]\nk = 0.001\n"
                  "turbulence = 0.5\nscale = 0.5\n"
                  "[[collider]]\ntype = \"sphere\"\ncenter = [0.0, 0.4, 0.0]\nradius = 0.5\n"
                  "restitution = 0.3\nfriction = 0.2\n") +
         (zeroSpring ? "[[spring]]\na = 0\nb = 1\nks = 0.0\nkd = 0.0\n" : "");
}

TEST(ParallelWorld, BlockSteppingIsBitIdenticalForEveryThreadCountAndToTheWholeSystemStep) {
  for (const bool fused : {false, true})
    for (const std::string integrator :
         {"symplectic-euler", "rk4", "verlet", "midpoint", "euler"}) {
      const std::string what = integrator + (fused ? " (fused)" : "");
      {
        auto blocks = testutil::worldOf(blockScene(integrator, false, fused));
        auto whole = testutil::worldOf(blockScene(integrator, true, fused));
        ASSERT_TRUE(blocks->steppedInBlocks()) << what;
        ASSERT_FALSE(whole->steppedInBlocks()) << what;
      }
      const State ref = runWorld(blockScene(integrator, true, fused), 1, 0, 8);
      for (int threads : {1, 2, 3})
        for (std::size_t grain : {std::size_t{0}, std::size_t{1}}) {
          const State b = runWorld(blockScene(integrator, false, fused), threads, grain, 8);
          EXPECT_TRUE(sameBits(b.x, ref.x)) << what << " x, threads " << threads;
          EXPECT_TRUE(sameBits(b.v, ref.v)) << what << " v, threads " << threads;
          EXPECT_EQ(std::memcmp(&b.energy, &ref.energy, sizeof(double)), 0) << what;
        }
    }
}

// The guard reports the first offending particle, as the one-thread scan does.
TEST(ParallelWorld, TheGuardNamesTheSameParticleForEveryThreadCount) {
  std::string first;
  for (int threads : {1, 2, 3}) {
    ThreadsGuard guard(threads, 1);
    auto world = testutil::worldOf(bigScene("symplectic-euler", 20000, ""));
    world->step(0.004);
    auto& v = world->particles.v;
    v[3 * 15000] = std::numeric_limits<double>::quiet_NaN();  // in the last thread's range
    v[3 * 9001 + 1] = 1e9;                                    // runaway, earlier: this one
    v[3 * 19999 + 2] = std::numeric_limits<double>::infinity();
    std::string what;
    try {
      world->checkStable();
    } catch (const UnstableError& e) {
      what = e.what();
    }
    EXPECT_CONTAINS(what, "particle 9001 ");
    if (threads == 1)
      first = what;
    else
      EXPECT_EQ(what, first);
  }
}

std::filesystem::path scratch() {
  static const auto dir = testutil::freshDir("parallel_" + std::to_string(::getpid()));
  return dir;
}

std::string traceOf(const std::string& scene, const std::string& args, const std::string& env,
                    const std::string& tag) {
  const auto out = scratch() / (tag + ".csv");
  const auto r =
      testutil::run("simulate '" + scene + "' -q --trace '" + out.string() + "' " + args, env);
  EXPECT_EQ(r.status, 0) << r.out;
  return testutil::readFile(out);
}

// Every shipped scene, briefly, with every loop cut into ranges (PARTSIM_PARALLEL_GRAIN=1:
// even 50-particle scenes run on all threads), against one thread.
TEST(ParallelTrace, EveryShippedSceneIsByteIdenticalForOneTwoAndThreeThreads) {
  int scenes = 0;
  for (const auto& e :
       std::filesystem::directory_iterator(std::string(PARTSIM_SOURCE_DIR) + "/scenes")) {
    if (e.path().extension() != ".toml") continue;
    ++scenes;
    const std::string name = e.path().stem().string(), path = e.path().string();
    const std::string one = traceOf(path, "--duration 0.15 --threads 1", "", name + "_1");
    ASSERT_GT(one.size(), 100u) << name;
    for (const std::string threads : {"2", "3"}) {
      const std::string many = traceOf(path, "--duration 0.15 --threads " + threads,
                                       "PARTSIM_PARALLEL_GRAIN=1", name + "_" + threads);
      EXPECT_TRUE(many == one) << name << ": --threads " << threads << " changed the trace";
    }
  }
  EXPECT_GE(scenes, 7);
}

// A large block with the default grains (the parallel paths as they run for users), and
// PARTSIM_THREADS as the way to choose the count.
TEST(ParallelTrace, ALargeSceneIsByteIdenticalForOneTwoAndThreeThreads) {
  const auto scene =
      testutil::writeFile(scratch() / "big.toml", bigScene("symplectic-euler", 15000, ""));
  const std::string one = traceOf(scene, "--threads 1", "", "big_1");
  EXPECT_TRUE(traceOf(scene, "--threads 2", "", "big_2") == one);
  EXPECT_TRUE(traceOf(scene, "", "PARTSIM_THREADS=3", "big_3") == one);
}

TEST(ParallelCli, BadThreadCountsAreUsageErrors) {
  const std::string scene = std::string(PARTSIM_SOURCE_DIR) + "/scenes/springs.toml";
  auto r = testutil::run("simulate '" + scene + "' -q --duration 0.1 --threads 0");
  EXPECT_EQ(r.status, 2);
  EXPECT_CONTAINS(r.out, "--threads");
  r = testutil::run("simulate '" + scene + "' -q --duration 0.1", "PARTSIM_THREADS=two");
  EXPECT_EQ(r.status, 2);
  EXPECT_CONTAINS(r.out, "PARTSIM_THREADS");
}

}  // namespace
