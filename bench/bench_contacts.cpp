// bench_contacts.cpp — particle contacts ([collisions] particles = true, sim/particle_contacts.h)
// against Bullet's rigid spheres, and their cost per particle from 10k to 1M particles.
// 1. Drop: 10 000 balls (r = 0.1 m, 1 kg) in a 25 × 16 × 25 lattice (spacing 0.25 m, 1 mm of
//    jitter) dropped from 0.5 m onto a ground plane, restitution 0.3, friction 0.5, 1/60 s
//    steps for STEPS steps (they land, pile and spread). partsim: symplectic Euler and the
//    contact stage (10 iterations) on THREADS threads. Bullet: btDiscreteDynamicsWorld,
//    btSphereShape, btDbvtBroadphase, the default btSequentialImpulseConstraintSolver (10
//    iterations), sleeping off (DISABLE_DEACTIVATION), one thread; its restitution and
//    friction are products of the two bodies', so each body gets the square root. Bullet's
//    spheres also spin (partsim's do not). The two alternate REPS times in this process;
//    printed: the median ms per step of each and the ratio partsim / Bullet.
// 2. Box: n = 10k, 100k, 1M (up to MAXN) balls (r = 0.05 m) in a lattice filling the lower
//    part of a closed box of six planes, random velocities up to 1 m/s, gravity, 1/60 s
//    steps: after 10 steps of warm-up the median ms per step over the next steps, ns per
//    particle-step and contacts per step.
// Usage: bench_contacts [STEPS=300] [REPS=3 (0: no drop)] [THREADS=1] [MAXN=1000000]
#include <btBulletDynamicsCommon.h>
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <memory>

#include "bench_util.h"
#include "core/parallel.h"
#include "sim/forces/unary.h"
#include "sim/random.h"
#include "sim/world.h"

using namespace partsim;

namespace {

constexpr double kDt = 1.0 / 60;

// The process's CPU time (all threads): on a shared machine the wall time also counts the
// time other processes took the cores; with one thread this is the time the work took.
double cpuNow() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
struct Timing {
  double wall = 0.0, cpu = 0.0;  // seconds per step
};
constexpr double kE = 0.3, kMu = 0.5;
using V3 = std::array<double, 3>;

// The drop's starting positions: a 25 × 16 × 25 lattice, spacing 0.25 m, from y = 0.5 m,
// every other layer shifted by half a spacing and everything by up to 2 cm at random, so that
// the balls land on each other off-centre and spread (a straight column of spheres that do
// not spin would stand).
std::vector<V3> dropLattice() {
  std::vector<V3> x;
  Pcg32 rng(5);
  for (int j = 0; j < 16; ++j)
    for (int k = 0; k < 25; ++k)
      for (int i = 0; i < 25; ++i) {
        const double shift = j % 2 ? 0.125 : 0.0;
        x.push_back({0.25 * (i - 12) + shift + 0.02 * rng.symmetric(), 0.5 + 0.25 * j,
                     0.25 * (k - 12) + shift + 0.02 * rng.symmetric()});
      }
  return x;
}

// A World of 1 kg balls of radius r at x (velocities v; empty: at rest), gravity, the planes
// (point, normal), symplectic Euler at 1/60 s, and the contact stage.
std::unique_ptr<World> contactWorld(const std::vector<V3>& x, const std::vector<V3>& v, double r,
                                    const std::vector<std::pair<V3, V3>>& planes) {
  auto w = std::make_unique<World>();
  ParticleSystem& ps = w->particles;
  ps.reserve(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    ParticleInit p;
    for (int d = 0; d < 3; ++d) {
      p.x[d] = x[i][d];
      p.v[d] = v.empty() ? 0.0 : v[i][d];
    }
    p.mass = 1.0;
    p.radius = static_cast<float>(r);
    ps.add(p);
  }
  w->permanent = ps.count();
  ps.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -9.81, 0}));
  w->integrator = makeIntegrator("symplectic-euler");
  w->dt = kDt;
  w->restSpeed = 2 * 9.81 * kDt;
  w->particleContacts = std::make_unique<ParticleContacts>(ParticleContactParams{kE, kMu, 10});
  for (const auto& [p, n] : planes) {
    w->colliders.push_back(std::make_unique<PlaneCollider>(p, n, ContactParams{kE, kMu}));
    w->particleContacts->addCollider(*w->colliders.back(), ContactParams{kE, kMu});
  }
  return w;
}

Timing runPartsim(const std::vector<V3>& start, int steps, double* meanHeight,
                  long long* contacts) {
  auto w = contactWorld(start, {}, 0.1, {{V3{0, 0, 0}, V3{0, 1, 0}}});
  const double t0 = bench::now(), c0 = cpuNow();
  for (int s = 0; s < steps; ++s) w->step(kDt);
  const Timing t{(bench::now() - t0) / steps, (cpuNow() - c0) / steps};
  double y = 0.0;
  for (std::size_t i = 0; i < w->particles.count(); ++i) y += w->particles.x[3 * i + 1];
  *meanHeight = y / static_cast<double>(w->particles.count());
  *contacts = w->particleContacts->lastContacts;
  return t;
}

Timing runBullet(const std::vector<V3>& start, int steps, double* meanHeight, long long* contacts) {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, -9.81f, 0));
  const btScalar e = std::sqrt(static_cast<btScalar>(kE)),
                 mu = std::sqrt(static_cast<btScalar>(kMu));
  btStaticPlaneShape groundShape(btVector3(0, 1, 0), 0);
  btRigidBody ground(btRigidBody::btRigidBodyConstructionInfo(0, nullptr, &groundShape));
  ground.setRestitution(e);
  ground.setFriction(mu);
  world.addRigidBody(&ground);
  btSphereShape sphere(0.1f);
  btVector3 inertia(0, 0, 0);
  sphere.calculateLocalInertia(1.0f, inertia);
  std::vector<std::unique_ptr<btDefaultMotionState>> motions;
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  for (const V3& x : start) {
    btTransform t;
    t.setIdentity();
    t.setOrigin(btVector3(static_cast<btScalar>(x[0]), static_cast<btScalar>(x[1]),
                          static_cast<btScalar>(x[2])));
    motions.push_back(std::make_unique<btDefaultMotionState>(t));
    bodies.push_back(std::make_unique<btRigidBody>(
        btRigidBody::btRigidBodyConstructionInfo(1.0f, motions.back().get(), &sphere, inertia)));
    bodies.back()->setActivationState(DISABLE_DEACTIVATION);
    bodies.back()->setRestitution(e);
    bodies.back()->setFriction(mu);
    world.addRigidBody(bodies.back().get());
  }
  const double t0 = bench::now(), c0 = cpuNow();
  for (int s = 0; s < steps; ++s) world.stepSimulation(static_cast<btScalar>(kDt), 0);
  const Timing t{(bench::now() - t0) / steps, (cpuNow() - c0) / steps};
  double y = 0.0;
  for (const auto& b : bodies) y += b->getCenterOfMassPosition().y();
  *meanHeight = y / static_cast<double>(bodies.size());
  *contacts = 0;
  for (int m = 0; m < dispatcher.getNumManifolds(); ++m)
    *contacts += dispatcher.getManifoldByIndexInternal(m)->getNumContacts();
  for (auto& b : bodies) world.removeRigidBody(b.get());
  world.removeRigidBody(&ground);
  return t;
}

// Balls in a closed box: a lattice of spacing 2.2 r filling the lower part, random velocities.
struct BoxRun {
  double msPerStep = 0.0, cpuMsPerStep = 0.0, contacts = 0.0;
};
BoxRun runBox(std::size_t n, int steps) {
  const double r = 0.05, s = 2.2 * r;
  const auto side = static_cast<std::size_t>(std::ceil(std::cbrt(2.5 * static_cast<double>(n))));
  const std::size_t layers = (n + side * side - 1) / (side * side);
  const double L = s * static_cast<double>(side), H = 3.0 * s * static_cast<double>(layers);
  std::vector<V3> x, v;
  Pcg32 rng(9);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i % side, b = (i / side) % side, c = i / (side * side);
    x.push_back({s * (static_cast<double>(a) + 0.5), r + s * static_cast<double>(c),
                 s * (static_cast<double>(b) + 0.5)});
    v.push_back({rng.symmetric(), rng.symmetric(), rng.symmetric()});
  }
  auto w = contactWorld(x, v, r,
                        {{V3{0, 0, 0}, V3{0, 1, 0}},
                         {V3{0, H, 0}, V3{0, -1, 0}},
                         {V3{0, 0, 0}, V3{1, 0, 0}},
                         {V3{L, 0, 0}, V3{-1, 0, 0}},
                         {V3{0, 0, 0}, V3{0, 0, 1}},
                         {V3{0, 0, L}, V3{0, 0, -1}}});
  for (int k = 0; k < 10; ++k) w->step(kDt);
  std::vector<double> t, c;
  double contacts = 0.0;
  for (int k = 0; k < steps; ++k) {
    const double t0 = bench::now(), c0 = cpuNow();
    w->step(kDt);
    t.push_back(bench::now() - t0);
    c.push_back(cpuNow() - c0);
    contacts += static_cast<double>(w->particleContacts->lastContacts);
  }
  return {1e3 * bench::median(t), 1e3 * bench::median(c), contacts / steps};
}

void drop(int steps, int reps, int threads) {
  const std::vector<V3> start = dropLattice();
  std::vector<double> tp, tb, cp, cb;
  double yp = 0.0, yb = 0.0;
  long long np = 0, nb = 0;
  for (int k = 0; k < reps; ++k) {
    const Timing p = runPartsim(start, steps, &yp, &np), b = runBullet(start, steps, &yb, &nb);
    tp.push_back(p.wall);
    cp.push_back(p.cpu);
    tb.push_back(b.wall);
    cb.push_back(b.cpu);
  }
  const double mp = 1e3 * bench::median(tp), mb = 1e3 * bench::median(tb);
  const double mcp = 1e3 * bench::median(cp), mcb = 1e3 * bench::median(cb);
  std::printf("drop: 10000 balls onto a plane, dt = 1/60 s, %d steps, medians of %d:\n", steps,
              reps);
  std::printf(
      "  partsim (%d thread%s): %.3f ms/step wall, %.3f ms/step CPU (at the end: mean height "
      "%.3f m, %lld contacts)\n",
      threads, threads == 1 ? "" : "s", mp, mcp, yp, np);
  std::printf(
      "  Bullet (1 thread):      %.3f ms/step wall, %.3f ms/step CPU (at the end: mean height "
      "%.3f m, %lld contact points)\n",
      mb, mcb, yb, nb);
  std::printf("  ratio partsim / Bullet: %.3f wall, %.3f CPU\n", mp / mb, mcp / mcb);
  std::printf("| contacts drop 10k vs Bullet | %.3f ms | %.3f ms | %.3f |\n", mp, mb, mp / mb);
}

void box(int threads, long long maxN) {
  std::printf("box: balls in a closed box, dt = 1/60 s (%d thread%s):\n", threads,
              threads == 1 ? "" : "s");
  for (const long long n : {10000LL, 100000LL, 1000000LL}) {
    if (n > maxN) break;
    const int boxSteps = static_cast<int>(std::clamp(3000000LL / n, 5LL, 60LL));
    const BoxRun b = runBox(static_cast<std::size_t>(n), boxSteps);
    std::printf(
        "  %8lld balls: %9.3f ms/step wall (%6.1f ns per particle-step), %9.3f ms/step CPU "
        "(%6.1f ns), %.0f contacts/step (median of %d steps)\n",
        n, b.msPerStep, 1e6 * b.msPerStep / static_cast<double>(n), b.cpuMsPerStep,
        1e6 * b.cpuMsPerStep / static_cast<double>(n), b.contacts, boxSteps);
    std::printf("| contacts box %lld | %.3f ms/step | %.1f ns/particle-step |\n", n, b.msPerStep,
                1e6 * b.msPerStep / static_cast<double>(n));
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int steps = argc > 1 ? std::atoi(argv[1]) : 300;
  const int reps = argc > 2 ? std::atoi(argv[2]) : 3;
  const int threads = argc > 3 ? std::atoi(argv[3]) : 1;
  const long long maxN = argc > 4 ? std::atoll(argv[4]) : 1000000;
  parallel::setThreads(threads);

  if (reps > 0) drop(steps, reps, threads);
  box(threads, maxN);
  return 0;
}
