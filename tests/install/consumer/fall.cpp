// fall.cpp — a program outside the partsim tree, built against an installed partsim (CMake
// package or pkg-config; tests/install/run.sh builds it both ways). It parses a scene from
// text, builds the World and steps it through the pipeline's own calls (advanceTo, fillFrame),
// then checks one particle under gravity alone against x(t) = x0 + v0 t + g t²/2.
// RK4 is exact for a constant acceleration, so only rounding (and the float Frame) is left:
// a wrong sign or size of g, a lost velocity or a first-order integrator
// (symplectic Euler is off by g h t / 2 = 4.9 mm here) fails the 0.1 mm tolerance.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "core/frame.h"
#include "core/version.h"
#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "sim/world.h"

int main() {
#ifdef PARTSIM_EXPECTED_VERSION
  if (std::strcmp(PARTSIM_VERSION, PARTSIM_EXPECTED_VERSION) != 0) {
    std::fprintf(stderr, "core/version.h says %s, the package says %s\n", PARTSIM_VERSION,
                 PARTSIM_EXPECTED_VERSION);
    return 1;
  }
#endif
  const double x0[3] = {0.5, 10.0, -0.25}, v0[3] = {1.0, 2.0, 0.5}, g[3] = {0.0, -9.81, 0.0};
  const double t = 1.0;
  const std::string scene = R"(
[scene]
name = "fall"
duration = 1.0
fps = 10

[solver]
integrator = "rk4"
dt = 0.001

[[particle]]
position = [0.5, 10.0, -0.25]
velocity = [1.0, 2.0, 0.5]
mass = 0.1

[[force]]
type = "gravity"
g = [0.0, -9.81, 0.0]
)";
  try {
    const partsim::SceneSpec spec = partsim::parseSceneText(scene, "fall.toml");
    auto world = partsim::buildWorld(spec);
    world->advanceTo(t);
    world->checkStable();
    partsim::Frame frame;
    world->fillFrame(frame);
    if (frame.particleCount() != 1) {
      std::fprintf(stderr, "expected 1 particle, the frame has %zu\n", frame.particleCount());
      return 1;
    }
    double worst = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double exact = x0[k] + v0[k] * t + 0.5 * g[k] * t * t;
      const double got = frame.positions[static_cast<std::size_t>(k)];
      std::printf("x[%d](%g s) = %.7f, exact %.7f\n", k, t, got, exact);
      worst = std::fmax(worst, std::fabs(got - exact));
    }
    if (!(worst < 1e-4)) {
      std::fprintf(stderr, "FAIL: |x - exact| = %g m (tolerance 1e-4 m)\n", worst);
      return 1;
    }
    std::printf("partsim %s: free fall matches x0 + v0 t + g t^2/2 within %.1e m\n",
                PARTSIM_VERSION, worst);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "FAIL: %s\n", e.what());
    return 1;
  }
  return 0;
}
