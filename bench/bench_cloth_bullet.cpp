// bench_cloth_bullet.cpp — partsim's implicit-Euler cloth against Bullet's soft-body cloth:
// a 64 × 64 grid, 1 m × 1 m, 0.5 kg, the four corners pinned, gravity, dt = 1/60 s, from flat
// and at rest for STEPS steps. partsim: structural + shear + bend springs, implicit Euler
// (B&W 1998) with the warm start, preconditioned by the additive multilevel and the hybrid (the
// default) at CG relative residuals 3e-2, 1e-2 and 1e-4, the v-cycle at 1e-2, and block Jacobi
// at 1e-4.
// Bullet: btSoftBodyHelpers::CreatePatch (structural + diagonal links), 10 position iterations
// (its default 1 explodes). Both single-threaded unless THREADS says otherwise (partsim only).
//
// Also Bullet with 40, 160 and 640 position iterations (one run each: what its strain costs to
// bring down), partsim's defaults on 2 threads, and the stiff cloth of issue 18 (2 m, 1 kg, two
// corners pinned, ks 2000/500/50; 2.5 × STEPS steps) against Bullet's patch of the same size.
// Prints the median time per step over interleaved repetitions, the ratio to Bullet, the CG
// iterations, each cloth's mean strain |l/r - 1| over its grid links at the end, and, from
// untimed runs, what each CG tolerance costs in accuracy: the largest distance of any node at
// any step from the same cloth solved to CG 1e-10 (the solver's error), beside the method's
// own error at dt = 1/60 (the same, 1e-10, against ten steps of 1/600 per step).
// Usage: bench_cloth_bullet [STEPS] [REPS] [THREADS]
#include <BulletSoftBody/btSoftBodyHelpers.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <BulletSoftBody/btSoftRigidDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include <cstdio>
#include <cstdlib>

#include "bench_util.h"
#include "core/parallel.h"

using namespace partsim;

namespace {

constexpr int kN = 64;
constexpr double kDt = 1.0 / 60;
using Pre = ImplicitEuler::Preconditioner;
constexpr Pre kDefault = Pre::Hybrid;  // IntegratorOptions' cg_preconditioner

struct Run {
  double seconds = 0.0, strain = 0.0;
  double cgPerSolve = 0.0;
};

// Bullet's cloth: the 1 m, 0.5 kg patch with its four corners pinned, or (stiff) the 2 m, 1 kg
// patch with two corners pinned (those of one edge), as bench::stiffClothWorld.
Run runBullet(int steps, int iterations = 10, bool stiff = false) {
  btSoftBodyRigidBodyCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btSoftRigidDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, -9.81f, 0));
  btSoftBodyWorldInfo& info = world.getWorldInfo();
  info.m_gravity = btVector3(0, -9.81f, 0);
  info.m_sparsesdf.Initialize();
  const btScalar half = stiff ? 1.0f : 0.5f;
  btSoftBody* cloth = btSoftBodyHelpers::CreatePatch(
      info, btVector3(-half, 1, half), btVector3(half, 1, half), btVector3(-half, 1, -half),
      btVector3(half, 1, -half), kN, kN, stiff ? 1 + 2 : 1 + 2 + 4 + 8, true);
  cloth->m_cfg.piterations = iterations;
  cloth->setTotalMass(stiff ? 1.0f : 0.5f);
  world.addSoftBody(cloth);
  const double t0 = bench::now();
  for (int k = 0; k < steps; ++k) world.stepSimulation(static_cast<btScalar>(kDt), 0);
  Run r;
  r.seconds = (bench::now() - t0) / steps;
  const double spacing = 2.0 * static_cast<double>(half) / (kN - 1);
  double sum = 0.0;
  int n = 0;
  for (int i = 0; i < cloth->m_links.size(); ++i) {
    const btSoftBody::Link& l = cloth->m_links[i];
    if (l.m_rl > 1.01 * spacing) continue;  // diagonals: only the grid links, as for partsim
    sum += std::abs((l.m_n[0]->m_x - l.m_n[1]->m_x).length() / l.m_rl - 1.0);
    ++n;
  }
  r.strain = sum / n;
  world.removeSoftBody(cloth);
  delete cloth;
  return r;
}

std::unique_ptr<World> partsimCloth(double cgTol, Pre pre, bool stiff = false) {
  auto world = stiff ? bench::stiffClothWorld(kN, cgTol) : bench::clothWorld(kN, cgTol);
  dynamic_cast<ImplicitEuler&>(*world->integrator).setPreconditioner(pre);
  return world;
}

Run runPartsim(int steps, double cgTol, Pre pre, bool stiff = false) {
  auto world = partsimCloth(cgTol, pre, stiff);
  const double t0 = bench::now();
  for (int k = 0; k < steps; ++k) world->step(kDt);
  Run r;
  r.seconds = (bench::now() - t0) / steps;
  r.strain = bench::structuralStrain(*world);
  const auto* ie = dynamic_cast<const ImplicitEuler*>(world->integrator.get());
  r.cgPerSolve = static_cast<double>(ie->cgIterations()) / static_cast<double>(ie->cgSolves());
  return r;
}

// The largest distance between a node of `x` and the same node of `ref`.
double maxDistance(const std::vector<double>& x, const std::vector<double>& ref) {
  double worst = 0.0;
  for (std::size_t i = 0; i + 2 < x.size(); i += 3) {
    double d2 = 0.0;
    for (int c = 0; c < 3; ++c) d2 += (x[i + c] - ref[i + c]) * (x[i + c] - ref[i + c]);
    worst = std::max(worst, std::sqrt(d2));
  }
  return worst;
}

struct Config {
  const char* label;
  double tol;
  Pre pre;
  int threads;  // partsim's simulation threads (0: THREADS, the command line's)
};

// The stiff cloth (bench::stiffClothWorld; Bullet's patch of the same size, mass and pins),
// STEPS steps, interleaved REPS times: Bullet at 10 position iterations, partsim at CG 1e-2
// with the multilevel, hybrid and v-cycle preconditioners.
void stiffCloth(int steps, int reps) {
  const Pre pres[] = {Pre::Multilevel, Pre::Hybrid, Pre::VCycle};
  const char* names[] = {"multilevel", "hybrid, the default", "v-cycle"};
  std::vector<double> tb, tp[3];
  Run b, p[3];
  for (int r = 0; r < reps; ++r) {
    b = runBullet(steps, 10, true);
    tb.push_back(b.seconds);
    for (int k = 0; k < 3; ++k) {
      p[k] = runPartsim(steps, 1e-2, pres[k], true);
      tp[k].push_back(p[k].seconds);
    }
  }
  const double mb = bench::median(tb);
  std::printf("stiff cloth 64 x 64, 2 m, 1 kg, two corners pinned, ks 2000/500/50, %d steps:\n",
              steps);
  for (int k = 0; k < 3; ++k) {
    const double m = bench::median(tp[k]);
    std::printf(
        "| stiff 64×64 cloth (2 m, 1 kg, ks 2000/500/50 N/m, two corners pinned), gravity, dt = "
        "1/60, implicit-euler (%s, warm start), CG rel. residual 1e-02, %d steps, 1 thread; mean "
        "strain %.2f %%, %.1f CG it/step | Bullet btSoftBody, the same patch, 10 position "
        "iterations; mean strain %.1f %% | %.3f ms/step | %.3f ms/step | %.2f× | ≤ 1.0×, strain "
        "≤ 1 %% | %s |\n",
        names[k], steps, 100 * p[k].strain, p[k].cgPerSolve, 100 * b.strain, 1e3 * m, 1e3 * mb,
        m / mb, (m <= mb && p[k].strain <= 0.01) ? "met" : "not met");
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int steps = argc > 1 ? std::atoi(argv[1]) : 240;
  const int reps = argc > 2 ? std::atoi(argv[2]) : 3;
  // Simulation threads for partsim (default 1, like the library; results are the same).
  const int threads = argc > 3 ? std::atoi(argv[3]) : 1;
  const Config configs[] = {
      {"multilevel + warm start", 3e-2, Pre::Multilevel, 0},
      {"multilevel + warm start", 1e-2, Pre::Multilevel, 0},
      {"multilevel + warm start", 1e-4, Pre::Multilevel, 0},
      {"hybrid + warm start (the defaults)", 3e-2, Pre::Hybrid, 0},
      {"hybrid + warm start (the defaults)", 1e-2, Pre::Hybrid, 0},
      {"hybrid + warm start (the defaults)", 1e-4, Pre::Hybrid, 0},
      {"v-cycle + warm start", 1e-2, Pre::VCycle, 0},
      {"block Jacobi + warm start", 1e-4, Pre::BlockJacobi, 0},
      {"the defaults, 2 threads", 1e-2, kDefault, 2},
  };
  const auto setThreadsFor = [&](const Config& c) {
    partsim::parallel::setThreads(c.threads ? c.threads : threads);
  };
  constexpr std::size_t kConfigs = sizeof configs / sizeof configs[0];

  // Timed, interleaved: Bullet, then every configuration, REPS times.
  std::vector<double> tb, tp[kConfigs];
  Run b, p[kConfigs];
  for (int r = 0; r < reps; ++r) {
    b = runBullet(steps);
    tb.push_back(b.seconds);
    for (std::size_t c = 0; c < kConfigs; ++c) {
      setThreadsFor(configs[c]);
      p[c] = runPartsim(steps, configs[c].tol, configs[c].pre);
      tp[c].push_back(p[c].seconds);
    }
  }
  partsim::parallel::setThreads(threads);
  // Bullet with more position iterations: what its strain costs to bring down (one run each).
  const int sweep[] = {40, 160, 640};
  Run bs[3];
  for (int k = 0; k < 3; ++k) bs[k] = runBullet(steps, sweep[k]);
  // Untimed: the reference (CG 1e-10) at every step, the method's error, each tolerance's.
  std::vector<std::vector<double>> ref;
  {
    auto w = partsimCloth(1e-10, Pre::Multilevel);
    for (int k = 0; k < steps; ++k) {
      w->step(kDt);
      ref.push_back(w->particles.x);
    }
  }
  double methodError = 0.0;
  {
    auto w = partsimCloth(1e-10, Pre::Multilevel);
    for (int k = 0; k < steps; ++k) {
      for (int s = 0; s < 10; ++s) w->step(kDt / 10);
      methodError = std::max(methodError, maxDistance(w->particles.x, ref[k]));
    }
  }
  double solverError[kConfigs] = {};
  for (std::size_t c = 0; c < kConfigs; ++c) {
    setThreadsFor(configs[c]);
    auto w = partsimCloth(configs[c].tol, configs[c].pre);
    for (int k = 0; k < steps; ++k) {
      w->step(kDt);
      solverError[c] = std::max(solverError[c], maxDistance(w->particles.x, ref[k]));
    }
  }

  const double mb = bench::median(tb);
  std::printf("cloth %d x %d, corners pinned, dt = 1/60 s, %d steps, medians of %d:\n", kN, kN,
              steps, reps);
  std::printf("  Bullet btSoftBody, 10 position iterations: %.3f ms/step, mean strain %.2f %%\n",
              1e3 * mb, 100 * b.strain);
  for (int k = 0; k < 3; ++k)
    std::printf(
        "  Bullet btSoftBody, %d position iterations (one run): %.3f ms/step, %.1fx the "
        "10's, mean strain %.2f %%\n",
        sweep[k], 1e3 * bs[k].seconds, bs[k].seconds / mb, 100 * bs[k].strain);
  std::printf("  method error of implicit Euler at dt = 1/60 (against dt = 1/600): %.1f mm\n",
              1e3 * methodError);
  std::printf(
      "  partsim implicit-euler: CG tolerance, preconditioner: ms/step, x Bullet, CG it/step, "
      "strain, largest node distance from CG 1e-10 (solver error)\n");
  double m[kConfigs];
  for (std::size_t c = 0; c < kConfigs; ++c) {
    m[c] = bench::median(tp[c]);
    std::printf(
        "    %.0e, %s: %.3f ms/step, %.2fx, %.1f it/step, strain %.2f %%, %.3f mm (%.2f %% "
        "of the method's)\n",
        configs[c].tol, configs[c].label, 1e3 * m[c], m[c] / mb, p[c].cgPerSolve, 100 * p[c].strain,
        1e3 * solverError[c], 100 * solverError[c] / methodError);
  }
  // The table rows (scripts/bench.sh collects lines starting "| "): the multilevel, hybrid and
  // v-cycle preconditioners at 1e-2, whose solver error is far below the method's, the defaults
  // at 1e-4, and at 1e-2 on 2 threads.
  for (std::size_t c :
       {std::size_t{1}, std::size_t{4}, std::size_t{5}, std::size_t{6}, std::size_t{8}}) {
    std::printf(
        "| 64×64 cloth (structural + shear + bend), pinned corners, gravity, dt = 1/60, "
        "implicit-euler (%s), CG rel. residual %.0e, %d steps, %d "
        "thread(s); mean strain "
        "%.2f %%, %.1f CG it/step, largest node distance from the CG 1e-10 solve %.2f mm (the "
        "method's own error at this dt: %.0f mm) | Bullet btSoftBody 64×64 patch, 10 position "
        "iterations; mean strain %.1f %% | %.3f ms/step | %.3f ms/step | %.2f× | ≤ 1.0×, "
        "strain ≤ 1 %% | %s |\n",
        configs[c].label, configs[c].tol, steps, configs[c].threads ? configs[c].threads : threads,
        100 * p[c].strain, p[c].cgPerSolve, 1e3 * solverError[c], 1e3 * methodError, 100 * b.strain,
        1e3 * m[c], 1e3 * mb, m[c] / mb, (m[c] <= mb && p[c].strain <= 0.01) ? "met" : "not met");
  }
  // At equal accuracy: Bullet with the position iterations that bring its strain to 2 % or
  // less (the last of the sweep), against the defaults at 1e-2.
  std::printf(
      "| the same cloth at equal accuracy: partsim's defaults (hybrid), CG rel. residual 1e-02, "
      "mean "
      "strain %.2f %% | Bullet btSoftBody, %d position iterations (one run); mean strain %.2f "
      "%% | %.3f ms/step | %.3f ms/step | %.3f× | (not a goal: shows the strain Bullet's time "
      "buys) | — |\n",
      100 * p[4].strain, sweep[2], 100 * bs[2].strain, 1e3 * m[4], 1e3 * bs[2].seconds,
      m[4] / bs[2].seconds);
  stiffCloth(5 * steps / 2, reps);
  return 0;
}
