// bench_effects.cpp — what a scene pays for effects it does not declare: nothing.
// The fountain's dynamics (gravity + drag + a ground plane, symplectic Euler) stepped by
// partsim's World — whose build also contains springs, attraction, fields, spheres, cloth,
// emitters, implicit and adaptive integrators — against a hand-written structure-of-arrays
// loop doing the same arithmetic with none of that code present ("floor"). Also the same
// World with every undeclared effect type instantiated beside it but not added to the
// scene. Run: ./build/bench/bench_effects  (Google Benchmark; report medians of repetitions).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "sim/forces/attraction.h"
#include "sim/forces/fields.h"
#include "sim/forces/spring.h"

using namespace partsim;

namespace {

constexpr double kH = 1.0 / 600, kG = -9.81, kDrag = 0.01;

std::string sceneText(long long n) {
  return "[scene]\nname = \"b\"\n[solver]\nintegrator = \"symplectic-euler\"\ndt = " +
         std::to_string(kH) + "\n[[particles]]\ncount = " + std::to_string(n) +
         "\nmin = [-1.0, 0.5, -1.0]\nmax = [1.0, 2.0, 1.0]\nvelocity_jitter = 2.0\n"
         "[[force]]\ntype = \"gravity\"\n[[force]]\ntype = \"drag\"\nk = " +
         std::to_string(kDrag) +
         "\n[[collider]]\ntype = \"plane\"\nrestitution = 0.5\nfriction = 0.2\n";
}

void BM_PartsimWorld(benchmark::State& state) {
  auto world = buildWorld(parseSceneText(sceneText(state.range(0)), "bench.toml"));
  for (auto _ : state) world->step(kH);
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

void BM_PartsimWorldBesideUnusedEffects(benchmark::State& state) {
  auto world = buildWorld(parseSceneText(sceneText(state.range(0)), "bench.toml"));
  // Every other effect type exists in the process, built and ready, but not in this scene.
  DampedSprings springs({SpringDef{0, 1, 10.0, 0.1, 1.0}});
  Attraction attraction(1.0, 0.1);
  Vortex vortex({0, 0, 0}, {0, 1, 0}, 1.0, 0.1, 0.0);
  SphereCollider sphere({0, 0, 0}, 1.0, ContactParams{});
  benchmark::DoNotOptimize(&springs);
  benchmark::DoNotOptimize(&attraction);
  benchmark::DoNotOptimize(&vortex);
  benchmark::DoNotOptimize(&sphere);
  for (auto _ : state) world->step(kH);
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

// The floor: the same arithmetic in plain arrays, no objects, no virtual calls.
void BM_Floor(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  auto world = buildWorld(parseSceneText(sceneText(state.range(0)), "bench.toml"));
  std::vector<double> x = world->particles.x, v = world->particles.v, m = world->particles.mass;
  for (auto _ : state) {
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) {
        const double f = (k == 1 ? m[i] * kG : 0.0) - kDrag * v[3 * i + k];
        v[3 * i + k] += kH * f / m[i];
        x[3 * i + k] += kH * v[3 * i + k];
      }
      // Ground: back onto y = 0, v_N reversed with restitution 0.5 (branch-free select).
      const double below = x[3 * i + 1] < 0.0 ? 1.0 : 0.0;
      x[3 * i + 1] *= 1.0 - below;
      v[3 * i + 1] *= 1.0 - 1.5 * below * (v[3 * i + 1] < 0.0 ? 1.0 : 0.0);
    }
    benchmark::DoNotOptimize(x.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

}  // namespace

BENCHMARK(BM_Floor)->Arg(100000);
BENCHMARK(BM_PartsimWorld)->Arg(100000);
BENCHMARK(BM_PartsimWorldBesideUnusedEffects)->Arg(100000);
BENCHMARK_MAIN();
