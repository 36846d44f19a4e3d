// bench_cloth_bullet.cpp — partsim's implicit-Euler cloth against Bullet's soft-body cloth:
// a 64 × 64 grid, 1 m × 1 m, 0.5 kg, the four corners pinned, gravity, dt = 1/60 s, from flat
// and at rest for STEPS steps. partsim: structural + shear + bend springs, implicit Euler
// (B&W 1998), CG to a relative residual of 1e-4, preconditioned by the mass diagonal (the
// default) and, in two more runs, by block Jacobi and by multilevel, each with a warm start.
// Bullet:
// btSoftBodyHelpers::CreatePatch (structural + diagonal links), 10 position iterations
// (its default 1 explodes). Both single-threaded. Prints the median time per step over
// interleaved repetitions, the ratio, the CG iterations, and each cloth's mean strain
// |l/r - 1| over its grid links at the end. Usage: bench_cloth_bullet [STEPS] [REPS]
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

struct Run {
  double seconds = 0.0, strain = 0.0;
  double cgPerSolve = 0.0;
};

Run runBullet(int steps) {
  btSoftBodyRigidBodyCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btSoftRigidDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, -9.81f, 0));
  btSoftBodyWorldInfo& info = world.getWorldInfo();
  info.m_gravity = btVector3(0, -9.81f, 0);
  info.m_sparsesdf.Initialize();
  btSoftBody* cloth = btSoftBodyHelpers::CreatePatch(
      info, btVector3(-0.5f, 1, 0.5f), btVector3(0.5f, 1, 0.5f), btVector3(-0.5f, 1, -0.5f),
      btVector3(0.5f, 1, -0.5f), kN, kN, 1 + 2 + 4 + 8, true);
  cloth->m_cfg.piterations = 10;
  cloth->setTotalMass(0.5f);
  world.addSoftBody(cloth);
  const double t0 = bench::now();
  for (int k = 0; k < steps; ++k) world.stepSimulation(static_cast<btScalar>(kDt), 0);
  Run r;
  r.seconds = (bench::now() - t0) / steps;
  const double spacing = 1.0 / (kN - 1);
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

Run runPartsim(int steps, double cgTol, ImplicitEuler::Preconditioner pre) {
  auto world = bench::clothWorld(kN, cgTol);
  if (pre != ImplicitEuler::Preconditioner::Mass) {  // + warm start (not the defaults)
    auto& ie = dynamic_cast<ImplicitEuler&>(*world->integrator);
    ie.setPreconditioner(pre);
    ie.setWarmStart(true);
  }
  const double t0 = bench::now();
  for (int k = 0; k < steps; ++k) world->step(kDt);
  Run r;
  r.seconds = (bench::now() - t0) / steps;
  r.strain = bench::structuralStrain(*world);
  const auto* ie = dynamic_cast<const ImplicitEuler*>(world->integrator.get());
  r.cgPerSolve = static_cast<double>(ie->cgIterations()) / static_cast<double>(ie->cgSolves());
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const int steps = argc > 1 ? std::atoi(argv[1]) : 240;
  const int reps = argc > 2 ? std::atoi(argv[2]) : 3;
  // Simulation threads for partsim (default 1, like the library; results are the same).
  partsim::parallel::setThreads(argc > 3 ? std::atoi(argv[3]) : 1);
  constexpr double kTol = 1e-4;
  using Pre = ImplicitEuler::Preconditioner;
  std::vector<double> tb, tp, tj, tm;
  Run b, p, j, ml;
  for (int r = 0; r < reps; ++r) {
    b = runBullet(steps);
    p = runPartsim(steps, kTol, Pre::Mass);
    j = runPartsim(steps, kTol, Pre::BlockJacobi);
    ml = runPartsim(steps, kTol, Pre::Multilevel);
    tb.push_back(b.seconds);
    tp.push_back(p.seconds);
    tj.push_back(j.seconds);
    tm.push_back(ml.seconds);
  }
  const double mb = bench::median(tb), mp = bench::median(tp), mj = bench::median(tj),
               mm = bench::median(tm);
  std::printf("cloth %d x %d, corners pinned, dt = 1/60 s, %d steps, medians of %d:\n", kN, kN,
              steps, reps);
  std::printf("  Bullet btSoftBody, 10 position iterations  %.3f ms/step, mean strain %.2f %%\n",
              1e3 * mb, 100 * b.strain);
  std::printf(
      "  partsim implicit-euler, CG 1e-4            %.3f ms/step, mean strain %.2f %%, "
      "%.1f CG iterations per step (mass diagonal, the default)\n",
      1e3 * mp, 100 * p.strain, p.cgPerSolve);
  std::printf(
      "  partsim implicit-euler, CG 1e-4            %.3f ms/step, mean strain %.2f %%, "
      "%.1f CG iterations per step (block Jacobi + warm start)\n",
      1e3 * mj, 100 * j.strain, j.cgPerSolve);
  std::printf(
      "  partsim implicit-euler, CG 1e-4            %.3f ms/step, mean strain %.2f %%, "
      "%.1f CG iterations per step (multilevel + warm start)\n",
      1e3 * mm, 100 * ml.strain, ml.cgPerSolve);
  std::printf(
      "| 64×64 cloth (structural + shear + bend), pinned corners, gravity, dt = 1/60, "
      "implicit-euler, CG rel. residual 1e-4, %d steps; mean strain %.2f %% (%.1f CG "
      "it/step) | Bullet btSoftBody 64×64 patch, 10 position iterations; mean strain "
      "%.1f %% | %.3f ms/step | %.3f ms/step | %.2f× | ≤ 1.0×, strain ≤ 2 %% | %s |\n",
      steps, 100 * p.strain, p.cgPerSolve, 100 * b.strain, 1e3 * mp, 1e3 * mb, mp / mb,
      (mp <= mb && p.strain <= 0.02) ? "met" : "not met");
  std::printf("  block Jacobi + warm start: %.3f ms/step, %.2f× Bullet, %.1f CG it/step, %s\n",
              1e3 * mj, mj / mb, j.cgPerSolve, (mj <= mb && j.strain <= 0.02) ? "met" : "not met");
  std::printf("  multilevel + warm start: %.3f ms/step, %.2f× Bullet, %.1f CG it/step, %s\n",
              1e3 * mm, mm / mb, ml.cgPerSolve,
              (mm <= mb && ml.strain <= 0.02) ? "met" : "not met");
  return 0;
}
