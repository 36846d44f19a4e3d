// test_cloth.cpp — the [[cloth]] generator: grid construction (particles, spring counts per
// kind, rest lengths, mass, pins), the triangle mesh (count, range, consistent winding),
// a hanging cloth under implicit-euler (no NaN, bounded strain and energy, pins still), the
// cloth dropped on a sphere (never inside it or below the ground), the Frame export (mesh,
// cloth particles filtered from the sphere list, shown sphere colliders), emitters next to
// a cloth (removal never shifts cloth or spring indices), and the validation errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "core/error.h"
#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "sim/cloth.h"
#include "sim/forces/spring.h"
#include "sim/particle_system.h"
#include "sim/world.h"
#include "solvers/implicit_euler.h"
#include "test_helpers.h"

using namespace partsim;
using testutil::errorOf;
using testutil::kHead;
using testutil::worldOf;

namespace {

const DampedSprings* springsNamed(const World& w, const std::string& prefix) {
  for (const auto& f : w.particles.forces())
    if (f->name().rfind(prefix, 0) == 0) return dynamic_cast<const DampedSprings*>(f.get());
  return nullptr;
}

double distance(const double* a, const double* b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

// Mean of (|l| - r) / r over a set of springs.
double meanStrain(const ParticleSystem& ps, const DampedSprings& s) {
  double sum = 0.0;
  for (const SpringDef& d : s.springs())
    sum += (distance(&ps.x[3 * d.a], &ps.x[3 * d.b]) - d.rest) / d.rest;
  return sum / static_cast<double>(s.springs().size());
}

}  // namespace

TEST(ClothGrid, ParticleAndSpringCountsPerKind) {
  for (auto [nu, nv] : {std::pair{2, 2}, std::pair{7, 5}, std::pair{3, 11}, std::pair{40, 40}}) {
    ParticleSystem ps;
    ps.add(ParticleInit{});  // something before the cloth: its range starts at 1
    ClothParams p;
    p.nu = nu, p.nv = nv;
    const ClothBuild b = buildCloth(ps, p);
    const std::size_t n = static_cast<std::size_t>(nu * nv);
    EXPECT_EQ(b.first, 1u);
    EXPECT_EQ(b.count, n);
    EXPECT_EQ(ps.count(), n + 1);
    EXPECT_EQ(b.structural.size(), static_cast<std::size_t>((nu - 1) * nv + nu * (nv - 1)));
    EXPECT_EQ(b.shear.size(), static_cast<std::size_t>(2 * (nu - 1) * (nv - 1)));
    EXPECT_EQ(b.bend.size(), static_cast<std::size_t>((nu - 2) * nv + nu * (nv - 2)));
    EXPECT_EQ(b.triangles.size(), static_cast<std::size_t>(6 * (nu - 1) * (nv - 1)));
    for (const auto* kind : {&b.structural, &b.shear, &b.bend})
      for (const SpringDef& s : *kind) {
        EXPECT_GE(s.a, b.first);
        EXPECT_GE(s.b, b.first);
        EXPECT_LT(s.a, b.first + n);
        EXPECT_LT(s.b, b.first + n);
        EXPECT_NE(s.a, s.b);
      }
  }
}

TEST(ClothGrid, PositionsRestLengthsAndMass) {
  ParticleSystem ps;
  ClothParams p;
  p.origin = {0.5, 2.0, -1.0};
  p.u = {2.0, 0.0, 0.0};
  p.v = {0.0, 0.6, -0.8};  // not perpendicular to anything special: a tilted cloth
  p.nu = 9, p.nv = 6;
  p.mass = 1.35;
  const ClothBuild b = buildCloth(ps, p);
  // Particle (i, j) at origin + i/(nu-1) u + j/(nv-1) v, index first + j nu + i.
  for (int j = 0; j < p.nv; ++j)
    for (int i = 0; i < p.nu; ++i)
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(ps.x[3 * static_cast<std::size_t>(j * p.nu + i) + static_cast<std::size_t>(k)],
                    p.origin[k] + i / 8.0 * p.u[k] + j / 5.0 * p.v[k], 1e-12);
  double total = 0.0;
  for (double m : ps.mass) {
    EXPECT_NEAR(m, 1.35 / 54.0, 1e-15);
    total += m;
  }
  EXPECT_NEAR(total, 1.35, 1e-12);
  // Rest length = initial distance, and the lengths the grid implies.
  const double du = 2.0 / 8, dv = 1.0 / 5, diag = std::hypot(du, dv);
  for (const SpringDef& s : b.structural) {
    EXPECT_DOUBLE_EQ(s.rest, distance(&ps.x[3 * s.a], &ps.x[3 * s.b]));
    EXPECT_TRUE(std::abs(s.rest - du) < 1e-12 || std::abs(s.rest - dv) < 1e-12) << s.rest;
    EXPECT_EQ(s.ks, p.structural.ks);
    EXPECT_EQ(s.kd, p.structural.kd);
  }
  for (const SpringDef& s : b.shear) {
    EXPECT_DOUBLE_EQ(s.rest, distance(&ps.x[3 * s.a], &ps.x[3 * s.b]));
    EXPECT_NEAR(s.rest, diag, 1e-12);
    EXPECT_EQ(s.ks, p.shear.ks);
  }
  for (const SpringDef& s : b.bend) {
    EXPECT_DOUBLE_EQ(s.rest, distance(&ps.x[3 * s.a], &ps.x[3 * s.b]));
    EXPECT_TRUE(std::abs(s.rest - 2 * du) < 1e-12 || std::abs(s.rest - 2 * dv) < 1e-12);
    EXPECT_EQ(s.ks, p.bend.ks);
  }
}

TEST(ClothGrid, KindsWithoutStiffnessOrDampingAreLeftOut) {
  ParticleSystem ps;
  ClothParams p;
  p.nu = p.nv = 4;
  p.bend = {0.0, 0.0};
  p.shear = {0.0, 0.1};  // damping only: still springs
  const ClothBuild b = buildCloth(ps, p);
  EXPECT_TRUE(b.bend.empty());
  EXPECT_EQ(b.shear.size(), 18u);
}

TEST(ClothGrid, TrianglesAreInRangeAndConsistentlyWound) {
  ParticleSystem ps;
  ClothParams p;
  p.origin = {-0.8, 1.6, 0.8};
  p.u = {1.6, 0, 0};
  p.v = {0, 0, -1.6};  // u × v = +y: the front faces up
  p.nu = 6, p.nv = 5;
  const ClothBuild b = buildCloth(ps, p);
  const std::size_t tris = b.triangles.size() / 3;
  ASSERT_EQ(tris, 2u * 5 * 4);
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;  // edge -> uses
  std::set<std::pair<std::uint32_t, std::uint32_t>> undirected;
  double area = 0.0;
  for (std::size_t t = 0; t < tris; ++t) {
    const std::uint32_t* v = &b.triangles[3 * t];
    for (int k = 0; k < 3; ++k) ASSERT_LT(v[k], b.count);
    ASSERT_TRUE(v[0] != v[1] && v[1] != v[2] && v[0] != v[2]);
    const double* a = &ps.x[3 * v[0]];
    const double* bb = &ps.x[3 * v[1]];
    const double* c = &ps.x[3 * v[2]];
    const double e1[3] = {bb[0] - a[0], bb[1] - a[1], bb[2] - a[2]};
    const double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double ny = e1[2] * e2[0] - e1[0] * e2[2];  // y of e1 × e2
    const double nx = e1[1] * e2[2] - e1[2] * e2[1], nz = e1[0] * e2[1] - e1[1] * e2[0];
    EXPECT_GT(ny, 0.0) << "triangle " << t << " faces down";
    EXPECT_NEAR(nx, 0.0, 1e-12);
    EXPECT_NEAR(nz, 0.0, 1e-12);
    area += 0.5 * ny;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t from = v[k], to = v[(k + 1) % 3];
      ++directed[{from, to}];
      undirected.insert({std::min(from, to), std::max(from, to)});
    }
  }
  EXPECT_NEAR(area, 1.6 * 1.6, 1e-12);  // the triangles tile the rectangle
  // Consistent winding: no directed edge is used twice (a shared edge is traversed once
  // each way), so the mesh is an oriented surface.
  for (const auto& [e, uses] : directed) EXPECT_EQ(uses, 1) << e.first << "->" << e.second;
  // Euler characteristic of a disc: V - E + F = 1.
  EXPECT_EQ(static_cast<long long>(b.count) - static_cast<long long>(undirected.size()) +
                static_cast<long long>(tris),
            1);
}

TEST(ClothScene, BuildsOneSpringObjectPerKindAndKeepsExplicitIndices) {
  auto w = worldOf(kHead + R"(
[[particle]]
position = [0.0, 3.0, 0.0]
[[particle]]
position = [0.0, 2.0, 0.0]
[[particles]]
count = 5
[[spring]]
a = 0
b = 1
[[cloth]]
resolution = [7, 5]
mass = 0.7
pins = ["top-corners", [3, 0], [0, 4]]
)");
  const ParticleSystem& ps = w->particles;
  ASSERT_EQ(ps.count(), 2u + 5u + 35u);
  ASSERT_EQ(w->cloths.size(), 1u);
  EXPECT_EQ(w->cloths[0].first, 7u);
  EXPECT_EQ(w->cloths[0].count, 35u);
  EXPECT_EQ(w->permanent, 42u);
  EXPECT_EQ(ps.x[1], 3.0);  // explicit particles first, in file order
  const auto* explicitSprings = springsNamed(*w, "springs x1");
  ASSERT_NE(explicitSprings, nullptr);
  EXPECT_EQ(explicitSprings->springs()[0].a, 0u);
  EXPECT_EQ(explicitSprings->springs()[0].b, 1u);
  ASSERT_NE(springsNamed(*w, "cloth structural springs x58"), nullptr);
  ASSERT_NE(springsNamed(*w, "cloth shear springs x48"), nullptr);
  ASSERT_NE(springsNamed(*w, "cloth bend springs x46"), nullptr);
  double mass = 0.0;
  for (std::size_t i = 7; i < ps.count(); ++i) mass += ps.mass[i];
  EXPECT_NEAR(mass, 0.7, 1e-12);
  // Pins: top-corners (0, 4), (6, 4), plus (3, 0) and (0, 4) again (counted once).
  std::set<std::size_t> pinned;
  for (std::size_t i = 7; i < ps.count(); ++i)
    if (ps.invMass[i] == 0.0) pinned.insert(i - 7);
  EXPECT_EQ(pinned, (std::set<std::size_t>{4 * 7 + 0, 4 * 7 + 6, 0 * 7 + 3}));
}

TEST(ClothScene, NamedPinSets) {
  const int nu = 5, nv = 4;
  auto set = [&](const std::string& name) {
    std::vector<GridCoord> out;
    EXPECT_TRUE(clothPinSet(name, nu, nv, out)) << name;
    return std::set<GridCoord>(out.begin(), out.end());
  };
  EXPECT_EQ(set("corners"), (std::set<GridCoord>{{0, 0}, {4, 0}, {0, 3}, {4, 3}}));
  EXPECT_EQ(set("top-corners"), (std::set<GridCoord>{{0, 3}, {4, 3}}));
  EXPECT_EQ(set("bottom-corners"), (std::set<GridCoord>{{0, 0}, {4, 0}}));
  EXPECT_EQ(set("left-corners"), (std::set<GridCoord>{{0, 0}, {0, 3}}));
  EXPECT_EQ(set("right-corners"), (std::set<GridCoord>{{4, 0}, {4, 3}}));
  EXPECT_EQ(set("top-edge").size(), 5u);
  EXPECT_TRUE(set("top-edge").count({2, 3}));
  EXPECT_EQ(set("left-edge").size(), 4u);
  EXPECT_TRUE(set("left-edge").count({0, 2}));
  EXPECT_TRUE(set("right-edge").count({4, 1}));
  EXPECT_TRUE(set("bottom-edge").count({3, 0}));
  EXPECT_EQ(set("edges").size(), 14u);  // 2·5 + 2·4 − 4 corners
  EXPECT_EQ(set("top-center"), (std::set<GridCoord>{{2, 3}}));
  EXPECT_EQ(set("center"), (std::set<GridCoord>{{2, 1}}));
  std::vector<GridCoord> out;
  EXPECT_FALSE(clothPinSet("middle", nu, nv, out));
  for (const auto& name : clothPinSetNames()) EXPECT_FALSE(set(name).empty()) << name;
}

// A 1 m × 1 m cloth held horizontally by its two top corners, let go: it swings down and
// hangs, under implicit-euler with a frame-sized step.
TEST(ClothDynamics, HangingClothStaysStableAndBarelyStretches) {
  auto w = worldOf(kHead + R"(
[solver]
integrator = "implicit-euler"
dt = 0.016666666666666666
cg_tolerance = 1e-8
cg_max_iterations = 1000
[[cloth]]
origin = [-0.5, 2.0, 0.0]
u = [1.0, 0.0, 0.0]
v = [0.0, 0.0, -1.0]
resolution = [25, 25]
mass = 0.3
pins = ["top-corners"]
[[force]]
type = "gravity"
)");
  World& world = *w;
  const ParticleSystem& ps = world.particles;
  const auto* structural = springsNamed(world, "cloth structural");
  ASSERT_NE(structural, nullptr);
  std::vector<std::size_t> pins;
  for (std::size_t i = 0; i < ps.count(); ++i)
    if (ps.invMass[i] == 0.0) pins.push_back(i);
  ASSERT_EQ(pins.size(), 2u);
  const std::vector<double> x0 = ps.x;
  const double e0 = world.energy();
  double worstStrain = 0.0, worstEnergy = e0, lowest = 2.0;
  for (int k = 1; k <= 180; ++k) {  // 3 s at 60 frames/s, one step each
    world.advanceTo(k / 60.0);
    ASSERT_NO_THROW(world.checkStable()) << "t = " << k / 60.0;
    for (double c : ps.x) ASSERT_TRUE(std::isfinite(c));
    worstStrain = std::max(worstStrain, meanStrain(ps, *structural));
    worstEnergy = std::max(worstEnergy, world.energy());
    for (std::size_t i = 0; i < ps.count(); ++i) lowest = std::min(lowest, ps.x[3 * i + 1]);
    for (std::size_t i : pins)
      for (int c = 0; c < 3; ++c) ASSERT_EQ(ps.x[3 * i + c], x0[3 * i + c]);  // exactly still
  }
  std::printf(
      "    mean structural strain: worst %.3f %%, final %.3f %%; energy %.4g J -> max %.4g "
      "J, final %.4g J; lowest y %.3f m\n",
      100 * worstStrain, 100 * meanStrain(ps, *structural), e0, worstEnergy, world.energy(),
      lowest);
  EXPECT_LT(worstStrain, 0.05);
  // Implicit Euler only dissipates: the total energy never rises above the start.
  EXPECT_LE(worstEnergy, e0 + 1e-6 * std::abs(e0));
  EXPECT_LT(world.energy(), e0);
  EXPECT_LT(lowest, 1.1);  // it did swing down (the far edge falls by about a metre)
}

// scenes/cloth.toml's cloth and colliders, for 4 s (it lands on the ball at 0.33 s and
// reaches the ground by about 3 s): no cloth particle is ever inside the ball or below the
// ground, checked after every step; the cloth never moves faster than its fall from 1.6 m
// allows, and after landing its energy stays below the start (collisions that pulled
// particles back out of the ball after each implicit step used to pump energy into the
// springs until the cloth flew off at hundreds of m/s); the structural springs stay within
// a few per cent.
TEST(ClothDynamics, ClothOnSphereNeverPenetratesNorGainsEnergy) {
  SceneSpec spec = parseScene(std::string(PARTSIM_SOURCE_DIR) + "/scenes/cloth.toml");
  ASSERT_EQ(spec.cloths.size(), 1u);
  auto w = buildWorld(spec);
  World& world = *w;
  const ParticleSystem& ps = world.particles;
  const ColliderSpec* sphere = nullptr;
  const ColliderSpec* ground = nullptr;
  for (const auto& c : spec.colliders) (c.type == "sphere" ? sphere : ground) = &c;
  ASSERT_TRUE(sphere && ground);
  const auto* structural = springsNamed(world, "cloth structural");
  ASSERT_NE(structural, nullptr);
  const double h = 1.0 / 60.0, e0 = world.energy();
  std::size_t touching = 0, onGround = 0, mostTouching = 0;
  double worstInside = 0.0, worstBelow = 0.0, fastest = 0.0, worstStrain = 0.0;
  double worstEnergy = e0, worstLaterEnergy = 0.0;  // over the run; after the landing
  for (int k = 1; k <= 4 * 60; ++k) {
    world.step(h);
    touching = onGround = 0;
    for (std::size_t i = 0; i < ps.count(); ++i) {
      const double* x = &ps.x[3 * i];
      const double* v = &ps.v[3 * i];
      const double d = distance(x, sphere->center.data()) - sphere->radius;
      const double y = x[1] - ground->point[1];
      ASSERT_TRUE(std::isfinite(d) && std::isfinite(v[0] + v[1] + v[2]));
      worstInside = std::min(worstInside, d);
      worstBelow = std::min(worstBelow, y);
      fastest = std::max(fastest, std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
      touching += d < 1e-3;
      onGround += y < 1e-3;
    }
    mostTouching = std::max(mostTouching, touching);
    worstEnergy = std::max(worstEnergy, world.energy());
    if (k > 30) worstLaterEnergy = std::max(worstLaterEnergy, world.energy());
    worstStrain = std::max(worstStrain, meanStrain(ps, *structural));
  }
  std::printf(
      "    deepest inside the ball %.3g m, below the ground %.3g m; up to %zu particles on "
      "the ball, at 4 s %zu on the ground; fastest %.2f m/s; energy %.4g J -> max %.4g J "
      "(after 0.5 s %.4g J), final %.4g J; mean structural strain at most %.2f %%\n",
      worstInside, worstBelow, mostTouching, onGround, fastest, e0, worstEnergy, worstLaterEnergy,
      world.energy(), 100 * worstStrain);
  EXPECT_GE(worstInside, -1e-9);
  EXPECT_GE(worstBelow, -1e-9);
  EXPECT_GT(mostTouching, 300u) << "the cloth should drape over the ball";
  EXPECT_GT(onGround, 50u) << "the cloth should reach the ground";
  EXPECT_LT(fastest, 6.0);  // free fall from 1.6 m: 5.6 m/s
  // The landing stores a transient in the springs (the first particles to touch are put
  // back on the ball while their neighbours still fall: +45–65 % for two steps, damped
  // at once); after it the energy stays below the start.
  EXPECT_LT(worstEnergy, 2.0 * e0);
  EXPECT_LT(worstLaterEnergy, e0);
  EXPECT_LT(worstStrain, 0.05);
}

// The landing must not depend on the CG iterates: the worst energy after it stays below
// the start, and nothing moves faster than free fall from the cloth's height, for CG
// tolerances around the scene's (and far below it). Friction used to be explicit: a cloth
// corner landing on the ground (mu 0.5) pressed with N up to ~1000 times its weight
// (springs squeezed against the ground) got h·mu·N/m ≈ 15–90 m/s of friction per step
// against a slide of 0.2–0.5 m/s (kinetic), or had up to mu·N of spring force cancelled
// (static) while the implicit step relaxed the springs, and was thrown off at 8–20 m/s:
// the energy jumped from ~3 J to 7–33 J at tolerances 1.1e-4, 9e-5, 1e-5 and 1e-6 (with the
// plane constraints of the implicit step switched off; with them the same throws waited
// for other iterates, e.g. another preconditioner). Friction now enters the implicit step
// as a drag (ParticleSystem::applyContactForces): it can stop a slide, never reverse it.
// The same at the scene's tolerance with the other preconditioners (other iterates again).
TEST(ClothDynamics, ClothOnSphereLandsWithoutSpikesForAnyCgTolerance) {
  using Pre = ImplicitEuler::Preconditioner;
  const std::pair<double, Pre> cases[] = {
      {1e-4, Pre::Mass},       {1.1e-4, Pre::Mass}, {9e-5, Pre::Mass},
      {1e-5, Pre::Mass},       {1e-6, Pre::Mass},   {1e-4, Pre::BlockJacobi},
      {1e-4, Pre::Multilevel}, {1e-4, Pre::Hybrid}, {1e-4, Pre::VCycle}};
  for (const auto& [tolerance, preconditioner] : cases) {
    const char* preName = preconditioner == Pre::Mass          ? "mass"
                          : preconditioner == Pre::BlockJacobi ? "block Jacobi"
                          : preconditioner == Pre::Multilevel  ? "multilevel"
                          : preconditioner == Pre::Hybrid      ? "hybrid"
                                                               : "v-cycle";
    SCOPED_TRACE("cg_tolerance " + std::to_string(tolerance) + ", " + preName);
    SceneSpec spec = parseScene(std::string(PARTSIM_SOURCE_DIR) + "/scenes/cloth.toml");
    spec.cgTolerance = tolerance;
    auto w = buildWorld(spec);
    World& world = *w;
    dynamic_cast<ImplicitEuler&>(*world.integrator).setPreconditioner(preconditioner);
    const ParticleSystem& ps = world.particles;
    const double h = 1.0 / 60.0, e0 = world.energy();
    double fastest = 0.0, worstLaterEnergy = 0.0;
    std::size_t fastestParticle = 0;
    int fastestStep = 0;
    for (int k = 1; k <= 2 * 60; ++k) {
      world.step(h);
      for (std::size_t i = 0; i < ps.count(); ++i) {
        const double* v = &ps.v[3 * i];
        const double speed = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        ASSERT_TRUE(std::isfinite(speed));
        if (speed > fastest) fastest = speed, fastestParticle = i, fastestStep = k;
      }
      if (k > 30) worstLaterEnergy = std::max(worstLaterEnergy, world.energy());
    }
    std::printf(
        "    cg_tolerance %g, %s: energy %.4g J, after 0.5 s at most %.4g J; fastest %.2f m/s "
        "(particle %zu, step %d)\n",
        tolerance, preName, e0, worstLaterEnergy, fastest, fastestParticle, fastestStep);
    EXPECT_LT(worstLaterEnergy, e0);
    EXPECT_LT(fastest, 6.0);  // free fall from 1.6 m: 5.6 m/s
  }
}

// CG needs A symmetric: xᵀ(A y) = yᵀ(A x). For cloth lying on the sphere and the ground
// (pressed particles filtered, friction as a drag) it was not, by ~1e-9 relative: the float
// contact normals are unit only to ~1e-7, so I - n nᵀ was not a projector and static
// friction's large drag c amplified the difference. That stalled CG at tight tolerances, and
// at cg_tolerance 1e-9 the scene blew up at step 32. Now the normals are made unit in double.
TEST(ClothDynamics, FilteredSystemWithContactsIsSymmetric) {
  SceneSpec spec = parseScene(std::string(PARTSIM_SOURCE_DIR) + "/scenes/cloth.toml");
  auto w = buildWorld(spec);
  World& world = *w;
  ParticleSystem& ps = world.particles;
  const double h = 1.0 / 60.0;
  for (int k = 0; k < 40; ++k) world.step(h);  // draped over the sphere, corners on the ground
  std::size_t pressed = 0;
  for (std::size_t i = 0; i < ps.count(); ++i) pressed += ps.resting[i] && ps.pressed[i];
  ASSERT_GT(pressed, 10u);
  const std::size_t n3 = 3 * ps.count();
  std::vector<double> f(n3), x(n3), y(n3), ax(n3), ay(n3);
  ps.forceEval(f.data());  // contacts and friction drags of this state
  ASSERT_TRUE(ps.prepareSystem(h));
  std::uint64_t s = 42;
  const auto rnd = [&] {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(s >> 11) / 9007199254740992.0 - 0.5;
  };
  double worst = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    for (std::size_t i = 0; i < n3; ++i) x[i] = rnd(), y[i] = rnd();
    ps.filter(x.data());
    ps.filter(y.data());
    ps.systemProduct(x.data(), ax.data());
    ps.filter(ax.data());
    ps.systemProduct(y.data(), ay.data());
    ps.filter(ay.data());
    double xay = 0.0, yax = 0.0, xax = 0.0;
    for (std::size_t i = 0; i < n3; ++i)
      xay += x[i] * ay[i], yax += y[i] * ax[i], xax += x[i] * ax[i];
    worst = std::max(worst, std::abs(xay - yax) / xax);
  }
  std::printf("    %zu pressed particles; worst |xᵀAy - yᵀAx| / xᵀAx = %.2e\n", pressed, worst);
  EXPECT_LT(worst, 1e-13);
}

// Kinetic friction can stop a slide in a step but never send it back. A particle sliding at
// 1 m/s on a plane (mu 0.5) under a strong gravity, 1000 m/s²: explicit friction would
// change its velocity by h·mu·g = 5 m/s a step and throw it back at 4 m/s. As a drag in the
// implicit step it slows to v/(1 + h·mu·g/v) each step and comes to rest going forward.
TEST(ClothSupport, ImplicitFrictionStopsASlideWithoutReversingIt) {
  auto w = worldOf(kHead + R"(
[solver]
integrator = "implicit-euler"
dt = 0.01
rest_speed = 0.01
[[particle]]
position = [0.0, 0.0, 0.0]
velocity = [1.0, 0.0, 0.0]
[[force]]
type = "gravity"
g = [0.0, -1000.0, 0.0]
[[collider]]
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
restitution = 0.0
friction = 0.5
)");
  const ParticleSystem& ps = w->particles;
  double vPrev = 1.0, xPrev = 0.0;
  for (int k = 1; k <= 20; ++k) {
    w->step(0.01);
    const double vx = ps.v[0], x = ps.x[0];
    EXPECT_GE(vx, 0.0) << "step " << k;            // never reversed
    EXPECT_LE(vx, vPrev + 1e-12) << "step " << k;  // only slowed
    EXPECT_GE(x, xPrev - 1e-12) << "step " << k;   // never back
    EXPECT_NEAR(ps.x[1], 0.0, 1e-9) << "step " << k;
    vPrev = vx, xPrev = x;
  }
  EXPECT_LT(vPrev, 1e-2);  // at rest (stuck) by the end
  EXPECT_LT(xPrev, 0.05);  // it stopped within a few steps, not sliding on at 1 m/s
}

// A particle sliding over the top of a frictionless sphere keeps its speed along it: the
// swept test used to put it back at its entry point on every other step (each step from
// the surface dips in along the chord), so it covered only ~60 % of the way and a cloth
// draped over the sphere stretched around such stalled particles.
TEST(ClothSupport, AParticleSlidesOverASphereWithoutStalling) {
  auto w = worldOf(kHead + R"(
[solver]
integrator = "symplectic-euler"
dt = 0.01
[[particle]]
position = [0.0, 1.0, 0.0]
velocity = [1.0, 0.0, 0.0]
[[force]]
type = "gravity"
[[collider]]
type = "sphere"
radius = 1.0
restitution = 0.0
)");
  for (int k = 1; k <= 10; ++k) w->advanceTo(k * 0.01);
  const double* x = w->particles.x.data();
  const double arc = std::atan2(x[0], x[1]);       // angle travelled over the top, radians
  EXPECT_NEAR(std::hypot(x[0], x[1]), 1.0, 1e-3);  // on it (or a tangent step above it)
  EXPECT_GT(arc, 0.095);  // at least ~1 m/s for 0.1 s (it speeds up as it goes over)
}

// B&W's filter for resting contact under implicit-euler: the normal component of a pressed
// particle's velocity change is removed, the tangential one kept; pinned particles lose all
// three; a particle resting but pulled off (not pressed) is free.
TEST(ClothSupport, ImplicitFilterRemovesThePressedNormalComponent) {
  ParticleSystem ps;
  for (int i = 0; i < 4; ++i) ps.add(ParticleInit{});
  ps.invMass[1] = 0.0;  // pinned
  ps.contactsEnabled = true;
  const float n[3] = {0.0f, 0.6f, 0.8f};
  for (std::size_t i : {2u, 3u}) {
    ps.resting[i] = 1;
    std::copy(n, n + 3, ps.contact[i].normal);
  }
  ps.pressed[2] = 1;  // pressed into the surface; 3 is resting but being pulled off
  std::vector<double> a = {1, 2, 3, 1, 2, 3, 1, 2, 3, 1, 2, 3};
  ps.filter(a.data());
  EXPECT_EQ(std::vector<double>(a.begin(), a.begin() + 3), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(std::vector<double>(a.begin() + 3, a.begin() + 6), (std::vector<double>{0, 0, 0}));
  EXPECT_NEAR(a[6] * n[0] + a[7] * n[1] + a[8] * n[2], 0.0, 1e-6);  // normal part gone
  EXPECT_NEAR(a[6], 1.0, 1e-12);                                    // tangential part kept
  EXPECT_NEAR(a[7] * 0.8 - a[8] * 0.6, 2 * 0.8 - 3 * 0.6, 1e-6);
  EXPECT_EQ(std::vector<double>(a.begin() + 9, a.end()), (std::vector<double>{1, 2, 3}));
}

TEST(ClothFrame, ExportsTheMeshAndHidesClothParticles) {
  const std::string scene = kHead + R"(
[[particle]]
position = [0.0, 3.0, 0.0]
color = [0.0, 1.0, 0.0]
[[particle]]
position = [1.0, 3.0, 0.0]
color = [0.0, 0.0, 1.0]
[[cloth]]
resolution = [4, 3]
front_color = [0.1, 0.2, 0.3]
back_color = [0.4, 0.5, 0.6]
[[cloth]]
origin = [0.0, 5.0, 0.0]
resolution = [2, 2]
show_particles = SHOW
[[particles]]
count = 3
)";
  for (const bool show : {false, true}) {
    std::string text = scene;
    text.replace(text.find("SHOW"), 4, show ? "true" : "false");
    auto w = worldOf(text);
    const ParticleSystem& ps = w->particles;
    ASSERT_EQ(ps.count(), 2u + 3u + 12u + 4u);  // explicit, block, cloth 1, cloth 2
    Frame f;
    w->fillFrame(f);
    ASSERT_EQ(f.meshes.size(), 2u);
    const MeshDraw& m = f.meshes[0];
    ASSERT_EQ(m.positions.size(), 3u * 12);
    EXPECT_EQ(m.indices.size(), 3u * 2 * 3 * 2);
    EXPECT_EQ(f.meshes[1].positions.size(), 3u * 4);
    for (std::size_t i = 0; i < 3 * 12; ++i)
      EXPECT_EQ(m.positions[i], static_cast<float>(ps.x[3 * 5 + i]));
    EXPECT_EQ(m.frontColor, (std::array<float, 3>{0.1f, 0.2f, 0.3f}));
    EXPECT_EQ(m.backColor, (std::array<float, 3>{0.4f, 0.5f, 0.6f}));
    for (std::uint32_t idx : m.indices) EXPECT_LT(idx, 12u);
    // Cloth 1 is never in the sphere list; cloth 2 only with show_particles. The others
    // keep their order: the explicit particles first, then the block.
    const std::size_t expected = 2 + 3 + (show ? 4 : 0);
    ASSERT_EQ(f.particleCount(), expected);
    ASSERT_EQ(f.positions.size(), 3 * expected);
    ASSERT_EQ(f.colors.size(), 3 * expected);
    EXPECT_EQ(f.positions[1], 3.0f);
    EXPECT_EQ(f.colors[1], 1.0f);  // green
    EXPECT_EQ(f.positions[3], 1.0f);
    EXPECT_EQ(f.colors[5], 1.0f);  // blue
    for (std::size_t k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c)
        EXPECT_EQ(f.positions[3 * (2 + k) + c], static_cast<float>(ps.x[3 * (2 + k) + c]));
    if (show) {
      for (std::size_t k = 0; k < 4; ++k)
        EXPECT_EQ(f.positions[3 * (5 + k) + 1], static_cast<float>(ps.x[3 * (17 + k) + 1]));
    }
    // A reused Frame is refilled, not appended to.
    w->fillFrame(f);
    EXPECT_EQ(f.meshes.size(), 2u);
    EXPECT_EQ(f.particleCount(), expected);
  }
}

TEST(ClothFrame, SceneWithoutClothExportsNoMeshes) {
  auto w = worldOf(kHead + "[[particles]]\ncount = 10\n[[force]]\ntype = \"gravity\"\n");
  EXPECT_TRUE(w->cloths.empty());
  Frame f;
  f.meshes.emplace_back();  // left over from some earlier use of the frame
  w->fillFrame(f);
  EXPECT_TRUE(f.meshes.empty());
  EXPECT_TRUE(f.spheres.empty());
  EXPECT_EQ(f.particleCount(), 10u);
}

TEST(ClothFrame, ShownSphereCollidersAreExported) {
  auto w = worldOf(kHead + R"(
[[collider]]
type = "sphere"
center = [1.0, 0.5, -2.0]
radius = 0.51
show = true
draw_radius = 0.5
color = [0.2, 0.3, 0.4]
[[collider]]
type = "sphere"
radius = 0.3
[[collider]]
type = "sphere"
center = [0.0, 2.0, 0.0]
radius = 0.25
show = true
)");
  Frame f;
  w->fillFrame(f);
  ASSERT_EQ(f.spheres.size(), 2u);
  EXPECT_EQ(f.spheres[0].center, (std::array<float, 3>{1.0f, 0.5f, -2.0f}));
  EXPECT_EQ(f.spheres[0].radius, 0.5f);
  EXPECT_EQ(f.spheres[0].color, (std::array<float, 3>{0.2f, 0.3f, 0.4f}));
  EXPECT_EQ(f.spheres[1].radius, 0.25f);  // draw_radius defaults to radius
  w->fillFrame(f);
  EXPECT_EQ(f.spheres.size(), 2u);
}

// Emitted particles die and are removed by stable compaction; everything built from the
// scene (explicit particles, their springs, the cloth) sits before the first emitted one,
// so no removal may shift it.
TEST(ClothWithEmitter, RemovalNeverShiftsClothOrSpringIndices) {
  auto w = worldOf(kHead + R"(
[solver]
integrator = "implicit-euler"
dt = 0.005
[[particle]]
position = [2.0, 3.0, 0.0]
pinned = true
[[particle]]
position = [2.0, 2.0, 0.0]
[[spring]]
a = 0
b = 1
ks = 200.0
[[cloth]]
origin = [-0.5, 1.5, 0.5]
resolution = [10, 10]
pins = ["corners"]
[[emitter]]
position = [0.0, 0.2, 0.0]
rate = 2000.0
lifetime = 0.05
lifetime_jitter = 0.04
speed = 2.0
[[force]]
type = "gravity"
)");
  World& world = *w;
  const ParticleSystem& ps = world.particles;
  ASSERT_EQ(world.permanent, 102u);
  const std::vector<std::uint64_t> ids(ps.id.begin(), ps.id.end());
  std::size_t peak = 0;
  long long removed = 0;
  for (int k = 1; k <= 60; ++k) {
    const std::size_t before = ps.count();
    world.advanceTo(k / 60.0);
    peak = std::max(peak, ps.count());
    removed += static_cast<long long>(before) - static_cast<long long>(ps.count());
    ASSERT_GE(ps.count(), 102u);
    for (std::size_t i = 0; i < 102; ++i) {
      ASSERT_EQ(ps.id[i], ids[i]) << "permanent particle " << i << " moved at frame " << k;
      ASSERT_EQ(ps.lifetime[i], 0.0);
    }
    for (std::size_t i = 102; i < ps.count(); ++i) ASSERT_GT(ps.lifetime[i], 0.0);
  }
  // Emitters did kill particles along the way (about 2000/s for 1 s, living ≤ 0.09 s).
  const auto* emitted = world.emitters[0].get();
  EXPECT_GT(emitted->emitted, 1500);
  EXPECT_LT(peak, 102u + 300u);
  EXPECT_GT(static_cast<long long>(emitted->emitted) - static_cast<long long>(ps.count() - 102),
            1000);
  // The cloth's pinned corners are still where they started (their indices still theirs).
  EXPECT_EQ(ps.invMass[2], 0.0);
  EXPECT_EQ(ps.x[3 * 2 + 1], 1.5);
  // And the mesh is exported from the right particles.
  Frame f;
  world.fillFrame(f);
  ASSERT_EQ(f.meshes.size(), 1u);
  for (std::size_t i = 0; i < 300; ++i)
    EXPECT_EQ(f.meshes[0].positions[i], static_cast<float>(ps.x[3 * 2 + i]));
  EXPECT_EQ(f.particleCount(), ps.count() - 100);
  (void)removed;
}

TEST(ClothScene, ValidationErrorsNameFileLineColumn) {
  const std::string c = kHead + "[[cloth]]\n";  // the cloth's keys start on line 4
  EXPECT_CONTAINS(errorOf(c + "resolution = [1, 5]\n"),
                  "bad.toml:4:15: [[cloth]] resolution: expected [nu, nv], particles along u and "
                  "v, each an integer 2 to 512, got the integer 1");
  EXPECT_CONTAINS(errorOf(c + "resolution = [5, 513]\n"), "bad.toml:4:18: [[cloth]] resolution");
  EXPECT_CONTAINS(errorOf(c + "resolution = [5]\n"),
                  "bad.toml:4:14: [[cloth]] resolution: expected [nu, nv]");
  EXPECT_CONTAINS(errorOf(c + "resolution = [5.0, 5]\n"), "got the number 5");
  EXPECT_CONTAINS(errorOf(c + "u = [0.0, 0.0, 0.0]\n"),
                  "bad.toml:4:5: [[cloth]] u: expected a non-zero edge vector");
  EXPECT_CONTAINS(errorOf(c + "u = [1.0, 0.0, 0.0]\nv = [-2.0, 0.0, 0.0]\n"),
                  "bad.toml:5:5: [[cloth]] v: expected u and v not parallel");
  EXPECT_CONTAINS(errorOf(c + "v = [1.0, 0.0]\n"),
                  "bad.toml:4:5: [[cloth]] v: expected an edge vector [x, y, z] in metres");
  EXPECT_CONTAINS(errorOf(c + "mass = 0.0\n"),
                  "bad.toml:4:8: [[cloth]] mass: expected a total mass in kg, > 0, got 0");
  EXPECT_CONTAINS(errorOf(c + "ks_shear = -1.0\n"),
                  "bad.toml:4:12: [[cloth]] ks_shear: expected a stiffness in N/m");
  EXPECT_CONTAINS(errorOf(c + "ks_structral = 10.0\n"),
                  "bad.toml:4:1: [[cloth]] ks_structral: unknown key; did you mean "
                  "'ks_structural'?");
  EXPECT_CONTAINS(errorOf(c + "pins = [\"corners\", \"top-corner\"]\n"),
                  "bad.toml:4:20: [[cloth]] pins: expected one of corners | top-corners");
  EXPECT_CONTAINS(errorOf(c + "pins = [\"top-corner\"]\n"), "(did you mean \"top-corners\"?)");
  EXPECT_CONTAINS(errorOf(c + "resolution = [4, 3]\npins = [[0, 0], [4, 0]]\n"),
                  "bad.toml:5:17: [[cloth]] pins: expected a list of pin sets");
  EXPECT_CONTAINS(errorOf(c + "resolution = [4, 3]\npins = [[0, 0], [4, 0]]\n"),
                  "0 <= i < 4 and 0 <= j < 3, got an array of 2");
  EXPECT_CONTAINS(errorOf(c + "pins = [[0, -1]]\n"), "bad.toml:4:9: [[cloth]] pins");
  EXPECT_CONTAINS(errorOf(c + "pins = [[0, 1, 2]]\n"), "got an array of 3");
  EXPECT_CONTAINS(errorOf(c + "pins = \"corners\"\n"),
                  "bad.toml:4:8: [[cloth]] pins: expected a list of pin sets");
  EXPECT_CONTAINS(errorOf(c + "front_color = [1.0, 2.0, 0.0]\n"),
                  "bad.toml:4:15: [[cloth]] front_color: expected colour components in [0, 1]");
  EXPECT_CONTAINS(errorOf(c + "show_particles = 1\n"),
                  "bad.toml:4:18: [[cloth]] show_particles: expected true or false");
  EXPECT_CONTAINS(errorOf(kHead + "[cloth]\nmass = 1.0\n"),
                  "bad.toml:3:1: scene file: cloth: expected an array of tables [[cloth]]");
  EXPECT_CONTAINS(errorOf(kHead + "[[clth]]\n"), "did you mean 'cloth'?");
  // The total over all cloths is capped (5 × 512² > 2²⁰).
  std::string many = kHead;
  for (int i = 0; i < 5; ++i) many += "[[cloth]]\nresolution = [512, 512]\n";
  EXPECT_CONTAINS(errorOf(many),
                  "bad.toml:12:14: [[cloth]] resolution: the [[cloth]] tables hold "
                  "1310720 particles together, more than the limit of 1048576");
  // A cloth is springs: not in a flow scene.
  EXPECT_CONTAINS(errorOf(kHead + "[[field]]\ntype = \"uniform\"\n[[cloth]]\n"),
                  "bad.toml:5:1: [[cloth]]: a scene with velocity fields");
  // The sphere drawing keys belong to spheres.
  EXPECT_CONTAINS(errorOf(kHead + "[[collider]]\ntype = \"plane\"\ndraw_radius = 0.5\n"),
                  "bad.toml:5:1: [[collider]] draw_radius: unknown key");
  EXPECT_CONTAINS(
      errorOf(kHead + "[[collider]]\ntype = \"sphere\"\ndraw_radius = 0.0\n"),
      "bad.toml:5:15: [[collider]] draw_radius: expected a drawn radius in metres, > 0");
}

TEST(ClothScene, ExampleSceneIsValid) {
  const SceneSpec s = parseScene(std::string(PARTSIM_SOURCE_DIR) + "/scenes/cloth.toml");
  ASSERT_EQ(s.cloths.size(), 1u);
  EXPECT_EQ(s.integrator, "implicit-euler");
  EXPECT_TRUE(s.cloths[0].params.pins.empty());
  bool shown = false;
  for (const auto& c : s.colliders) shown = shown || (c.type == "sphere" && c.show);
  EXPECT_TRUE(shown);
}

TEST(ClothTrails, AClothDrawnAsAMeshGetsNoTrailsWhileOtherParticlesDo) {
  auto w = worldOf(kHead + R"(
[render]
trails = 4
[[particle]]
position = [0.0, 2.0, 0.0]
velocity = [1.0, 0.0, 0.0]
[[cloth]]
origin = [-0.5, 1.0, 0.5]
u = [1.0, 0.0, 0.0]
v = [0.0, 0.0, -1.0]
resolution = [4, 4]
pins = ["corners"]
[[force]]
type = "gravity"
)");
  Frame f;
  for (int k = 0; k <= 5; ++k) {
    w->advanceTo(k / 30.0);
    w->fillFrame(f);
  }
  ASSERT_EQ(f.trails.size(), 1u);
  EXPECT_EQ(f.trails[0].offsets.size(), 2u);  // one trail: the lone particle's
  EXPECT_EQ(f.particleCount(), 1u);
  ASSERT_EQ(f.meshes.size(), 1u);
}
