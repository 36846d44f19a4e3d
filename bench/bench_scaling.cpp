// bench_scaling.cpp — how partsim's cost grows. (1) ns per particle-step of the fountain-type
// step (gravity + drag + ground plane, symplectic Euler, doubles; World::step in this
// process, set-up excluded) from 10k to 4M particles, about 40M particle-steps per size.
// (2) The cloth of bench_cloth_bullet from 16² to 128² particles: time per step and CG
// iterations per step (implicit Euler, dt = 1/60, CG relative residual 1e-4), and the mean
// strain of the grid links at the end. Single-threaded. Prints Markdown rows.
// (3) cloth-self: the cloth of (2) dropped corner first to fold onto itself, as
// scenes/cloth-fold.toml, at 32² and 64²: the self-collision stage's time per step, alone and
// in the whole step (against the same cloth without it, stepped in turn); the stage also in
// thread-CPU time. `cloth-self 64`: the 64² cloth only.
// (4) cloth-threads (not in all): the 64², 128² and 256² cloths at CG 1e-2 on 1 and 2 threads.
// Usage: bench_scaling [particles|cloth|cloth-self [32|64]|all|cloth-threads]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "bench_util.h"
#include "core/parallel.h"

using namespace partsim;

int main(int argc, char** argv) {
  const char* what = argc > 1 ? argv[1] : "all";
  const bool all = std::strcmp(what, "all") == 0;
  if (all || std::strcmp(what, "particles") == 0) {
    std::printf(
        "| particles | steps | ns per particle-step (median of 3) | working set (x, v, m, 1/m) |\n"
        "|---|---|---|---|\n");
    for (const long long n : {10000LL, 100000LL, 1000000LL, 4000000LL}) {
      const int steps = static_cast<int>(std::max(10LL, 40000000LL / n));
      auto w = bench::particleWorld(n, "symplectic-euler", 1e-3, 0.01,
                                    "[[collider]]\ntype = \"plane\"\nrestitution = 0.5\n"
                                    "friction = 0.2\n");
      w->step(1e-3);  // first touch
      std::vector<double> t;
      for (int r = 0; r < 3; ++r) {
        const double t0 = bench::now();
        for (int k = 0; k < steps; ++k) w->step(1e-3);
        t.push_back(bench::now() - t0);
      }
      std::printf("| %lld | %d | %.2f | %.0f MB |\n", n, steps,
                  1e9 * bench::median(t) / (static_cast<double>(n) * steps),
                  static_cast<double>(n) * 64 / 1e6);
      std::fflush(stdout);
    }
    std::printf("\n");
  }
  if (all || std::strcmp(what, "cloth") == 0) {
    std::printf(
        "| cloth | springs | preconditioner | steps | ms per step | CG iterations per step | mean "
        "strain |\n|---|---|---|---|---|---|---|\n");
    for (const int nu : {16, 32, 64, 128})
      for (const auto pre :
           {ImplicitEuler::Preconditioner::Mass, ImplicitEuler::Preconditioner::BlockJacobi,
            ImplicitEuler::Preconditioner::Multilevel, ImplicitEuler::Preconditioner::Hybrid,
            ImplicitEuler::Preconditioner::VCycle}) {
        const int steps = nu <= 64 ? 120 : 60;
        auto w = bench::clothWorld(nu, 1e-4);
        dynamic_cast<ImplicitEuler&>(*w->integrator).setPreconditioner(pre);  // + warm start
        std::size_t springs = 0;
        for (const auto& f : w->particles.forces())
          if (const auto* s = dynamic_cast<const DampedSprings*>(f.get()))
            springs += s->springs().size();
        const double t0 = bench::now();
        for (int k = 0; k < steps; ++k) w->step(1.0 / 60);
        const double per = (bench::now() - t0) / steps;
        const auto* ie = dynamic_cast<const ImplicitEuler*>(w->integrator.get());
        std::printf(
            "| %d×%d | %zu | %s | %d | %.3f | %.1f | %.2f %% |\n", nu, nu, springs,
            pre == ImplicitEuler::Preconditioner::Mass          ? "mass diagonal + warm start"
            : pre == ImplicitEuler::Preconditioner::BlockJacobi ? "block Jacobi + warm start"
            : pre == ImplicitEuler::Preconditioner::Multilevel  ? "multilevel + warm start"
            : pre == ImplicitEuler::Preconditioner::Hybrid ? "hybrid + warm start (the defaults)"
                                                           : "v-cycle + warm start",
            steps, 1e3 * per,
            static_cast<double>(ie->cgIterations()) / static_cast<double>(ie->cgSolves()),
            100 * bench::structuralStrain(*w));
        std::fflush(stdout);
      }
  }
  if (all || std::strcmp(what, "cloth-self") == 0) {
    // Self-collision on the folding cloth: per step, the stage alone (its own timers: wall
    // clock, and the thread's CPU time, which other load on the machine does not stretch) and
    // the whole step, with and without it, medians over the 240 steps (4 s: the fall, the pile
    // and the rest); the stage's mean and busiest step; pairs pushed per step. A second
    // argument picks one cloth size (e.g. 64).
    std::printf(
        "| cloth | steps | self-collision stage, ms per step: median | mean | slowest step | "
        "thread CPU: median | mean | slowest | whole step with it, median ms | without it | "
        "pushes per step |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const int nu : {32, 64}) {
      if (argc > 2 && std::atoi(argv[2]) != nu) continue;
      constexpr int kSteps = 240;
      std::vector<double> stage, cpu, with, without;
      auto on = bench::clothFoldWorld(nu, true);
      auto off = bench::clothFoldWorld(nu, false);
      const ClothSelfCollision& self = *on->selfCollision;
      for (int k = 0; k < kSteps; ++k) {  // interleaved: the same machine state for both
        const double s0 = self.seconds, c0 = self.cpuSeconds, t0 = bench::now();
        on->step(1.0 / 60);
        const double t1 = bench::now();
        off->step(1.0 / 60);
        const double t2 = bench::now();
        stage.push_back(self.seconds - s0);
        cpu.push_back(self.cpuSeconds - c0);
        with.push_back(t1 - t0);
        without.push_back(t2 - t1);
      }
      std::printf("| %d×%d | %d | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.0f |\n",
                  nu, nu, kSteps, 1e3 * bench::median(stage), 1e3 * self.seconds / kSteps,
                  1e3 * *std::max_element(stage.begin(), stage.end()), 1e3 * bench::median(cpu),
                  1e3 * self.cpuSeconds / kSteps, 1e3 * *std::max_element(cpu.begin(), cpu.end()),
                  1e3 * bench::median(with), 1e3 * bench::median(without),
                  static_cast<double>(self.contacts) / kSteps);
      std::fflush(stdout);
    }
  }
  if (std::strcmp(what, "cloth-threads") == 0) {
    // The cloths on 1 and 2 simulation threads (the defaults at CG 1e-2), interleaved,
    // median of 3: where the implicit solve gains from the second core.
    std::printf(
        "| cloth | steps | ms per step, 1 thread | 2 threads | speed-up "
        "|\n|---|---|---|---|---|\n");
    for (const int nu : {64, 128, 256}) {
      const int steps = nu <= 64 ? 240 : nu <= 128 ? 60 : 20;
      std::vector<double> t[2];
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 2; ++k) {
          parallel::setThreads(k + 1);
          auto w = bench::clothWorld(nu, 1e-2);
          const double t0 = bench::now();
          for (int s = 0; s < steps; ++s) w->step(1.0 / 60);
          t[k].push_back((bench::now() - t0) / steps);
        }
      parallel::setThreads(1);
      const double one = bench::median(t[0]), two = bench::median(t[1]);
      std::printf("| %d×%d | %d | %.2f | %.2f | %.2f× |\n", nu, nu, steps, 1e3 * one, 1e3 * two,
                  one / two);
      std::fflush(stdout);
    }
  }
  return 0;
}
