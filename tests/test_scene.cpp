// test_scene.cpp — scene parsing and every validation error: each names file:line:column,
// the key, and what was expected; each is an InputError (exit 2).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "test_helpers.h"

using namespace partsim;
using testutil::errorOf;
using testutil::kHead;
using testutil::worldOf;

namespace {}  // namespace

TEST(SceneParse, ReadsEveryContractTable) {
  const std::string text = R"(
[scene]
name = "demo"
duration = 2.5
fps = 24
seed = 42
[solver]
integrator = "rk4"
dt = 0.005
tolerance = 1e-5
[camera]
eye = [1.0, 2.0, 3.0]
target = [0.0, 0.5, 0.0]
up = [0.0, 1.0, 0.0]
fov = 60
[render]
width = 320
height = 240
background = [0.1, 0.2, 0.3]
[[particle]]
position = [0.0, 1.0, 0.0]
mass = 2.0
color = [1.0, 0.0, 0.0]
pinned = true
[[particle]]
position = [0.0, 2.0, 0.0]
[[particles]]
count = 100
min = [-1.0, 0.0, -1.0]
max = [1.0, 2.0, 1.0]
[[spring]]
a = 0
b = 1
ks = 50.0
[[force]]
type = "gravity"
[[force]]
type = "drag"
k = 0.2
[[force]]
type = "attraction"
k = 1.0
softening = 0.1
[[collider]]
type = "plane"
normal = [0.0, 2.0, 0.0]
restitution = 0.3
[[collider]]
type = "sphere"
center = [0.0, 0.5, 0.0]
radius = 0.3
)";
  const SceneSpec s = parseSceneText(text, "demo.toml");
  EXPECT_EQ(s.name, "demo");
  EXPECT_EQ(s.fps, 24);
  EXPECT_EQ(s.frameCount(), 61);  // round(2.5 × 24) + 1
  EXPECT_EQ(s.seed, 42u);
  EXPECT_EQ(s.integrator, "rk4");
  EXPECT_DOUBLE_EQ(s.dt, 0.005);
  EXPECT_FLOAT_EQ(s.camera.fovDeg, 60.0f);
  EXPECT_EQ(s.render.width, 320);
  ASSERT_EQ(s.particles.size(), 2u);
  EXPECT_TRUE(s.particles[0].pinned);
  EXPECT_EQ(s.particles[0].mass, 2.0);
  ASSERT_EQ(s.blocks.size(), 1u);
  EXPECT_EQ(s.blocks[0].count, 100);
  ASSERT_EQ(s.springs.size(), 1u);
  EXPECT_EQ(s.springs[0].rest, -1.0);  // default: the initial distance
  ASSERT_EQ(s.forces.size(), 3u);
  EXPECT_DOUBLE_EQ(s.forces[0].g[1], -9.81);
  ASSERT_EQ(s.colliders.size(), 2u);
  EXPECT_DOUBLE_EQ(s.colliders[0].normal[1], 1.0);  // normalised
  EXPECT_DOUBLE_EQ(s.colliders[0].contact.restitution, 0.3);

  auto w = buildWorld(s);
  EXPECT_EQ(w->particles.count(), 102u);
  EXPECT_EQ(w->particles.invMass[0], 0.0);      // pinned
  EXPECT_EQ(w->particles.forces().size(), 4u);  // gravity, drag, attraction, springs
  EXPECT_EQ(w->colliders.size(), 2u);
  EXPECT_TRUE(w->emitters.empty());
  for (std::size_t i = 2; i < 102; ++i) {  // the block is inside its box
    EXPECT_GE(w->particles.x[3 * i + 1], 0.0);
    EXPECT_LE(w->particles.x[3 * i + 1], 2.0);
  }
}

TEST(SceneParse, ShippedScenesAreValidAndNamedAfterTheirFile) {
  int n = 0;
  for (const auto& e :
       std::filesystem::directory_iterator(std::string(PARTSIM_SOURCE_DIR) + "/scenes")) {
    if (e.path().extension() != ".toml") continue;
    const SceneSpec s = parseScene(e.path().string());
    EXPECT_EQ(s.name, e.path().stem().string());
    // Shipped scenes are at most 10 s at 30 fps (301 frames); one that comes to rest ends soon
    // after it does (README "Scenes"), but none is shorter than 3 s.
    EXPECT_EQ(s.fps, 30) << s.name;
    EXPECT_GE(s.frameCount(), 91) << s.name;
    EXPECT_LE(s.frameCount(), 301) << s.name;
    EXPECT_EQ(s.render.width, 1280) << s.name;
    EXPECT_EQ(s.render.height, 720) << s.name;
    ++n;
  }
  EXPECT_GE(n, 6);
}

TEST(SceneErrors, MissingAndEmptyFiles) {
  try {
    parseScene("/nonexistent/dir/scene.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_CONTAINS(std::string(e.what()), "/nonexistent/dir/scene.toml");
    EXPECT_CONTAINS(std::string(e.what()), "cannot open");
  }
  EXPECT_CONTAINS(errorOf(""), "bad.toml:1:1: missing the required table [scene]");
  EXPECT_CONTAINS(errorOf("[scene]\n"), "bad.toml:1:1: [scene]: missing required key 'name'");
}

TEST(SceneErrors, MalformedTomlNamesLineAndColumn) {
  EXPECT_CONTAINS(errorOf(kHead + "fps = = 3\n"), "bad.toml:3:");
  EXPECT_CONTAINS(errorOf(kHead + "fps = = 3\n"), "TOML syntax error");
  EXPECT_CONTAINS(errorOf("[scene\nname = \"x\"\n"), "bad.toml:1:");
}

TEST(SceneErrors, UnknownKeysSuggestTheNearestName) {
  EXPECT_CONTAINS(errorOf(kHead + "[solver]\ndtt = 0.1\n"),
                  "bad.toml:4:1: [solver] dtt: unknown key; did you mean 'dt'?");
  EXPECT_CONTAINS(errorOf(kHead + "fsp = 30\n"), "did you mean 'fps'?");
  EXPECT_CONTAINS(errorOf(kHead + "[camra]\neye = [0.0, 1.0, 2.0]\n"), "did you mean 'camera'?");
  EXPECT_CONTAINS(errorOf(kHead + "[[force]]\ntype = \"gravity\"\ngg = [0.0, 1.0, 0.0]\n"),
                  "bad.toml:5:1: [[force]] gg: unknown key; did you mean 'g'?");
  EXPECT_CONTAINS(errorOf(kHead + "[[force]]\ntype = \"gravty\"\n"), "did you mean \"gravity\"?");
  EXPECT_CONTAINS(errorOf(kHead + "[solver]\nintegrator = \"rk5\"\n"),
                  "bad.toml:4:14: [solver] integrator: expected one of euler");
}

TEST(SceneErrors, WrongTypes) {
  EXPECT_CONTAINS(errorOf(kHead + "fps = \"thirty\"\n"),
                  "bad.toml:3:7: [scene] fps: expected frames per second, 1 to 1000, got the "
                  "string \"thirty\"");
  EXPECT_CONTAINS(errorOf(kHead + "fps = 29.97\n"), "[scene] fps: expected frames per second");
  EXPECT_CONTAINS(errorOf(kHead + "[camera]\neye = [1.0, 2.0]\n"),
                  "bad.toml:4:7: [camera] eye: expected an array of 3 numbers, got an array of 2");
  EXPECT_CONTAINS(errorOf(kHead + "[render]\nground = 1\n"),
                  "[render] ground: expected true or false");
  EXPECT_CONTAINS(errorOf("solver = 3\n" + kHead), "expected a table [solver]");
  EXPECT_CONTAINS(errorOf(kHead + "[[particle]]\nmass = \"1kg\"\n"),
                  "bad.toml:4:8: [[particle]] mass: expected a mass in kg, > 0, got the string");
}

TEST(SceneErrors, NanAndInfinityAreRejected) {
  EXPECT_CONTAINS(errorOf(kHead + "[solver]\ndt = nan\n"),
                  "bad.toml:4:6: [solver] dt: expected a time step in seconds, > 0 and <= 10, got "
                  "the number nan (NaN and infinity are not allowed)");
  EXPECT_CONTAINS(errorOf(kHead + "[[particle]]\nposition = [0.0, inf, 0.0]\n"),
                  "[[particle]] position:");
  EXPECT_CONTAINS(errorOf(kHead + "duration = -inf\n"), "NaN and infinity are not allowed");
}

TEST(SceneErrors, OutOfRangeValues) {
  EXPECT_CONTAINS(errorOf(kHead + "[[particle]]\nmass = -1.0\n"),
                  "bad.toml:4:8: [[particle]] mass: expected a mass in kg, > 0, got -1");
  EXPECT_CONTAINS(errorOf(kHead + "[[particle]]\nmass = 0\n"), "[[particle]] mass: expected");
  EXPECT_CONTAINS(errorOf(kHead + "[solver]\ndt = -0.01\n"), "bad.toml:4:6: [solver] dt:");
  EXPECT_CONTAINS(errorOf(kHead + "[solver]\ndt = 0.0\n"), "[solver] dt:");
  EXPECT_CONTAINS(
      errorOf(kHead + "[[collider]]\ntype = \"plane\"\nrestitution = 1.5\n"),
      "bad.toml:5:15: [[collider]] restitution: expected a restitution in [0, 1], got 1.5");
  EXPECT_CONTAINS(errorOf(kHead + "[[collider]]\ntype = \"plane\"\nfriction = -0.1\n"),
                  "[[collider]] friction: expected a friction in [0, 1]");
  EXPECT_CONTAINS(errorOf(kHead + "fps = 0\n"), "bad.toml:3:7: [scene] fps:");
  EXPECT_CONTAINS(errorOf(kHead + "[[collider]]\ntype = \"plane\"\nnormal = [0.0, 0.0, 0.0]\n"),
                  "bad.toml:5:10: [[collider]] normal: expected a non-zero direction");
  EXPECT_CONTAINS(errorOf(kHead + "[render]\nbackground = [1.2, 0.0, 0.0]\n"),
                  "[render] background: expected colour components in [0, 1]");
  EXPECT_CONTAINS(errorOf(kHead + "[[spring]]\na = 0\nb = 1\n"),
                  "[[spring]] a: expected an index of a [[particle]]");
}

TEST(SceneErrors, ABoxNeedsMaxAboveMinOnEveryAxis) {
  EXPECT_CONTAINS(
      errorOf(kHead + "[[collider]]\ntype = \"box\"\nmin = [0, 0, 0]\nmax = [1, 0, 1]\n"),
      "bad.toml:6:7: [[collider]] max: expected max > min on every axis, but on y min is 0 and "
      "max is 0");
  // Only min given: its value is at fault (the default max is [1, 2, 1]).
  EXPECT_CONTAINS(errorOf(kHead + "[[collider]]\ntype = \"box\"\nmin = [0, 0, 3]\n"),
                  "bad.toml:5:7: [[collider]] min: expected max > min on every axis, but on z");
  EXPECT_CONTAINS(errorOf(kHead + "[[collider]]\ntype = \"box\"\ninside = 1\n"),
                  "bad.toml:5:10: [[collider]] inside:");
}

TEST(SceneErrors, DegenerateCamera) {
  EXPECT_CONTAINS(errorOf(kHead + "[camera]\neye = [0.0, 1.0, 0.0]\ntarget = [0.0, 1.0, 0.0]\n"),
                  "bad.toml:3:1: [camera]: degenerate camera: eye and target are the same point");
  EXPECT_CONTAINS(errorOf(kHead + "[camera]\neye = [0.0, 5.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\n"),
                  "'up' is parallel to the view direction");
  EXPECT_CONTAINS(errorOf(kHead + "[camera]\nfov = 180\n"), "[camera] fov:");
}

TEST(SceneErrors, SizesThatWouldExhaustMemory) {
  EXPECT_CONTAINS(errorOf(kHead + "[render]\nwidth = 100000\n"),
                  "bad.toml:4:9: [render] width: expected a size in pixels, 2 to 8192, got 100000");
  EXPECT_CONTAINS(errorOf(kHead + "[[particles]]\ncount = 1000000000\n"),
                  "bad.toml:4:9: [[particles]] count: expected a particle count");
  EXPECT_CONTAINS(errorOf(kHead + "[[particles]]\ncount = 15000000\n[[particles]]\ncount = "
                                  "15000000\n"),
                  "more than the limit of 20000000");
  EXPECT_CONTAINS(errorOf(kHead + "[[emitter]]\nrate = 1e8\nlifetime = 10.0\n"), "rate × lifetime");
  EXPECT_CONTAINS(errorOf(kHead + "duration = 100000.0\nfps = 1000\n"), "more than 1000000 frames");
}

TEST(SceneErrors, NameMustNotEscapeTheOutputFolder) {
  for (const char* name : {"../evil", "a/b", "..", "/abs", ""}) {
    const std::string msg = errorOf(std::string("[scene]\nname = \"") + name + "\"\n");
    EXPECT_CONTAINS(msg, "bad.toml:2:8: [scene] name: expected a plain name");
  }
}

TEST(SceneErrors, OverridesAreValidatedToo) {
  SceneSpec s = parseSceneText(kHead, "ok.toml");
  s.dt = -1;
  EXPECT_THROW(validateOverrides(s), InputError);
  s.dt = 0.01;
  s.integrator = "rk5";
  try {
    validateOverrides(s);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_CONTAINS(std::string(e.what()), "--integrator");
  }
  s.integrator = "rk4";
  s.render.width = 9000;
  EXPECT_THROW(validateOverrides(s), InputError);
}
