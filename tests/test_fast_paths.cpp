// The fast layer's contract (core/fast_paths.h): every fast path gives the bits of the
// reference path it replaces. Each shipped scene is run with every fixed-step integrator,
// once with the fast paths (particle blocks with fused force loops, in-place second-order
// steps) and once with the reference paths only (fast::setEnabled(false)), and the states
// must be bit-identical. The test also checks that the two runs really took different
// routes: a block-stepped system never writes the whole system's force accumulators ps.f,
// the reference derivEval always does.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "core/fast_paths.h"
#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "sim/world.h"
#include "solvers/integrator.h"

namespace partsim {
namespace {

struct SceneRun {
  ParticleState state;
  bool forcesWritten = false;  // ps.f holds a nonzero force after the run
};

SceneRun runScene(const std::string& path, const std::string& method, bool fastPaths,
                  double duration) {
  fast::setEnabled(fastPaths);
  SceneSpec spec = parseScene(path);
  spec.integrator = method;
  auto world = buildWorld(spec);
  // Frame by frame, stopping after the first frame the blow-up guard rejects (an explicit
  // method on a stiff cloth or chain runs away, as the CLI would stop it with exit 3):
  // stepping a runaway cloth on through self-collision costs minutes and compares nothing.
  for (int k = 1; k <= static_cast<int>(std::lround(duration * spec.fps)); ++k) {
    world->advanceTo(static_cast<double>(k) / spec.fps);
    try {
      world->checkStable();
    } catch (const std::exception&) {
      break;
    }
  }
  fast::setEnabled(true);
  const auto& f = world->particles.f;
  return {world->particles.particleState(),
          std::any_of(f.begin(), f.end(), [](double fi) { return fi != 0.0; })};
}

template <typename T>
bool sameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

TEST(FastPaths, EveryShippedSceneAndIntegratorGivesTheReferenceBits) {
  int compared = 0, blockStepped = 0;
  for (const auto& e :
       std::filesystem::directory_iterator(std::string(PARTSIM_SOURCE_DIR) + "/scenes")) {
    if (e.path().extension() != ".toml") continue;
    const std::string path = e.path().string(), name = e.path().stem().string();
    for (const std::string method : {"euler", "midpoint", "rk4", "symplectic-euler", "verlet"}) {
      SceneRun fast, reference;
      try {
        fast = runScene(path, method, true, 0.2);
        reference = runScene(path, method, false, 0.2);
      } catch (const std::exception& ex) {  // e.g. a field scene that rejects the method
        fast::setEnabled(true);
        continue;
      }
      ++compared;
      const std::string what = name + " with " + method;
      EXPECT_GT(fast.state.count(), 0u) << what;
      EXPECT_TRUE(sameBits(fast.state.x, reference.state.x)) << what << ": positions differ";
      EXPECT_TRUE(sameBits(fast.state.v, reference.state.v)) << what << ": velocities differ";
      EXPECT_TRUE(sameBits(fast.state.sticking, reference.state.sticking)) << what;
      EXPECT_TRUE(sameBits(fast.state.resting, reference.state.resting)) << what;
      EXPECT_EQ(fast.state.t, reference.state.t) << what;
      if (!fast.forcesWritten && reference.forcesWritten) ++blockStepped;
    }
  }
  EXPECT_GE(compared, 25);
  // Scenes of per-particle forces only (fountain, bounce, ...) were block-stepped.
  EXPECT_GE(blockStepped, 5);
}

TEST(FastPaths, TheEnvironmentVariableIsReadAndTheSwitchIsProcessWide) {
  // PARTSIM_REFERENCE is unset in the test environment: the fast paths are on by default.
  EXPECT_TRUE(fast::enabled());
  fast::setEnabled(false);
  EXPECT_FALSE(fast::enabled());
  fast::setEnabled(true);
  EXPECT_TRUE(fast::enabled());
}

}  // namespace
}  // namespace partsim
