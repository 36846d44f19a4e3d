// The implicit step's one pass over the springs (sim/fast/spring_step_terms.h,
// DampedSprings::applyAndPrepareImplicit, ParticleSystem::forceEvalAndPrepare) against the
// reference's two (Force::apply, then prepareImplicit): the same forces, the same (∂f/∂x)·v, the
// same linearisation (the step matrix's graph and product), bit for bit, from the AVX2 and the
// plain copy, on 1, 2 and 3 threads; on springs of every kind the reference treats apart: zero
// length, compressed (t clamped at 0), no stiffness or no damping, directions of every sign.
#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <memory>
#include <vector>

#include "core/fast_paths.h"
#include "core/parallel.h"
#include "sim/fast/spring_step_terms.h"
#include "sim/forces/spring.h"
#include "sim/forces/unary.h"
#include "sim/particle_system.h"
#include "sim/random.h"

using namespace partsim;

namespace {

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

struct Restore {  // fast paths on, the AVX2 copy, one thread, when a test ends
  ~Restore() {
    fast::setEnabled(true);
    fast::usePortableSpringStepTerms(false);
    parallel::setThreads(1);
  }
};

// n particles at random, particle 1 on particle 0 (a zero-length spring), and `count` springs
// (`count` not a multiple of 4: the AVX2 copy's remainder), most between near neighbours.
ParticleSystem randomSystem(std::size_t n, std::size_t count, std::uint64_t seed) {
  ParticleSystem ps;
  Pcg32 rng(seed, 7);
  for (std::size_t i = 0; i < n; ++i) {
    ParticleInit p;
    for (int k = 0; k < 3; ++k) p.x[k] = rng.symmetric(), p.v[k] = rng.symmetric();
    p.mass = 0.5 + rng.uniform();
    ps.add(p);
  }
  for (int k = 0; k < 3; ++k)
    ps.x[3 + static_cast<std::size_t>(k)] = ps.x[static_cast<std::size_t>(k)];
  std::vector<SpringDef> defs;
  for (std::size_t j = 0; j < count; ++j) {
    SpringDef s;
    s.a = j == 0 ? 0 : rng.next() % n;
    s.b = j == 0 ? 1 : (s.a + 1 + rng.next() % 20) % n;
    s.ks = j % 7 == 3 ? 0.0 : 10 + 100 * rng.uniform();
    s.kd = j % 5 == 2 ? 0.0 : rng.uniform();
    s.rest = 2.0 * rng.uniform();  // many compressed
    defs.push_back(s);
  }
  ps.addForce(std::make_unique<Gravity>(std::array<double, 3>{0.0, -9.81, 0.0}));
  ps.addForce(std::make_unique<DampedSprings>(defs));
  return ps;
}

struct StepTerms {
  std::vector<double> f, kv, edges, product;
};

// forceEvalAndPrepare, then the graph and the product of the step matrix on a fixed vector.
StepTerms stepTerms(ParticleSystem& ps, double h) {
  const std::size_t n3 = 3 * ps.count();
  StepTerms t{std::vector<double>(n3), std::vector<double>(n3), {}, std::vector<double>(n3)};
  EXPECT_TRUE(ps.forceEvalAndPrepare(h, t.f.data(), t.kv.data()));
  std::vector<SystemEdge> edges;
  std::vector<double> node(2 * n3);
  EXPECT_TRUE(ps.systemGraph(edges, node.data()));
  for (const SystemEdge& e : edges) {
    t.edges.push_back(static_cast<double>(e.a) + 0.5 * static_cast<double>(e.b));
    t.edges.insert(t.edges.end(), e.c, e.c + 6);
  }
  std::vector<double> p(n3);
  for (std::size_t i = 0; i < n3; ++i) p[i] = static_cast<double>(i % 11) - 5.0;
  ps.systemProduct(p.data(), t.product.data());
  return t;
}

void expectSame(const StepTerms& a, const StepTerms& b, const char* what) {
  EXPECT_TRUE(sameBits(a.f, b.f)) << what << ": forces";
  EXPECT_TRUE(sameBits(a.kv, b.kv)) << what << ": (df/dx) v";
  EXPECT_TRUE(sameBits(a.edges, b.edges)) << what << ": graph";
  EXPECT_TRUE(sameBits(a.product, b.product)) << what << ": product";
}

}  // namespace

TEST(FastPathsSprings, OnePassGivesTheTwoPassesBitsOnEveryCopyAndThreadCount) {
  Restore restore;
  ParticleSystem ps = randomSystem(3000, 9003, 21);
  const double h = 1.0 / 60;
  fast::setEnabled(false);
  const StepTerms reference = stepTerms(ps, h);
  fast::setEnabled(true);
  for (int threads : {1, 2, 3}) {
    parallel::setThreads(threads);
    for (bool portable : {false, true}) {
      fast::usePortableSpringStepTerms(portable);
      expectSame(stepTerms(ps, h), reference, portable ? "plain C++" : "AVX2");
    }
  }
}

// The spring force's own pass, called directly: what it adds to f and kv is exactly what apply
// and prepareImplicit add, and its linearisation is theirs; a spring of zero length adds nothing.
TEST(FastPathsSprings, TheSpringPassAddsWhatApplyAndPrepareImplicitAdd) {
  Restore restore;
  ParticleSystem ps = randomSystem(500, 1501, 5);
  auto& springs = dynamic_cast<DampedSprings&>(*ps.forces()[1]);
  const double h = 0.01;
  const std::size_t n3 = 3 * ps.count();
  std::vector<double> kvRef(n3, 0.25), kv(n3, 0.25);
  std::vector<SystemEdge> ref, fused;
  std::fill(ps.f.begin(), ps.f.end(), 0.5);
  springs.apply(ps);
  springs.prepareImplicit(ps, h, kvRef.data());
  const std::vector<double> fRef = ps.f;
  springs.addSystemEdges(ref);
  for (bool portable : {false, true}) {
    fast::usePortableSpringStepTerms(portable);
    std::fill(ps.f.begin(), ps.f.end(), 0.5);
    std::fill(kv.begin(), kv.end(), 0.25);
    springs.applyAndPrepareImplicit(ps, h, kv.data());
    EXPECT_TRUE(sameBits(ps.f, fRef)) << "portable " << portable;
    EXPECT_TRUE(sameBits(kv, kvRef)) << "portable " << portable;
    fused.clear();
    springs.addSystemEdges(fused);
    ASSERT_EQ(fused.size(), ref.size());
    EXPECT_EQ(0, std::memcmp(fused.data(), ref.data(), ref.size() * sizeof(SystemEdge)))
        << "portable " << portable;
  }
  // Springs 0 (zero length): no force, no linearisation.
  EXPECT_EQ(ref[0].c[0], 0.0);
  EXPECT_EQ(ref[0].c[3], 0.0);
  // The pass is not trivially the reference: f and kv changed from where they started.
  EXPECT_NE(ps.f[3 * 5], 0.5);
  EXPECT_NE(kv[3 * 5 + 1], 0.25);
}
