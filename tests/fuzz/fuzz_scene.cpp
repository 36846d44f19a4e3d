// fuzz_scene.cpp — see fuzz_scene.h.
#include "fuzz_scene.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <string_view>

#include "core/error.h"
#include "scene/toml.h"
#include "scene/toml_guard.h"
#include "scene/world_builder.h"

namespace partsim::fuzz {
namespace {

// Scenes small enough to build and step on every input (the fuzzer runs thousands a second;
// pairwise attraction is O(n²) per evaluation, rk4 makes four).
constexpr long long kMaxBuiltParticles = 2000;
constexpr long long kMaxAttractingParticles = 200;
constexpr std::size_t kMaxBuiltSprings = 20000;
constexpr int kMaxStepIterations = 1000;  // implicit-euler's cg_max_iterations

// Where the guard stops (invalid TOML it leaves to toml++), toml++ must fail too: it must not
// parse past a place the guard has not checked.
void expectTomlFailsWhereTheGuardStopped(std::string_view text) {
  TomlGuardResult g;
  try {
    g = guardTomlText(text, "fuzz.toml");
  } catch (const InputError&) {
    return;  // refused by the guard itself
  }
  if (g.complete) return;
  try {
    (void)toml::parse(text, std::string_view("fuzz.toml"));
  } catch (const toml::parse_error&) {
    return;
  }
  throw std::logic_error("the guard stopped at byte " + std::to_string(g.stoppedAt) +
                         " but toml++ parsed the whole text");
}

bool smallEnough(const SceneSpec& s) {
  std::size_t springs = s.springs.size();
  for (const auto& c : s.cloths) springs += 6 * static_cast<std::size_t>(c.params.nu * c.params.nv);
  const auto lanes = static_cast<long long>(std::max<std::size_t>(1, s.compareIntegrators.size()));
  const bool attraction = std::any_of(s.forces.begin(), s.forces.end(),
                                      [](const ForceSpec& f) { return f.type == "attraction"; });
  const long long n = s.maxParticleEstimate() * lanes;
  return n <= (attraction ? kMaxAttractingParticles : kMaxBuiltParticles) &&
         springs <= kMaxBuiltSprings && s.cgMaxIterations <= kMaxStepIterations;
}

// Builds the worlds, runs the blow-up guard, fills a Frame and takes one step of each.
void buildAndStep(const SceneSpec& s) {
  Frame frame, scratch;
  auto lanes = buildLanes(s);
  try {
    for (auto& w : lanes) w->checkStable();
    fillLanesFrame(s, lanes, frame, scratch);
    for (auto& w : lanes) {
      w->step(std::min(s.dt, 1.0 / s.fps));
      w->checkStable();
    }
    fillLanesFrame(s, lanes, frame, scratch);
  } catch (const UnstableError&) {
    // exit 3: an expected outcome of some scenes
  }
}

}  // namespace

void fuzzScene(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  expectTomlFailsWhereTheGuardStopped(text);
  SceneSpec spec;
  try {
    spec = parseSceneText(text, "fuzz.toml");
  } catch (const InputError&) {
    return;  // exit 2: the expected outcome of most inputs
  }
  if (smallEnough(spec)) buildAndStep(spec);
}

}  // namespace partsim::fuzz
