// test_effects.cpp — "simulate only the effects a scene calls for": a scene builds exactly
// the effect objects it declares, and code for undeclared effects never runs (the contact
// pass, springs, trails, flow, mesh/trail/collider render passes stay at zero).
#include <gtest/gtest.h>

#include "render/renderer.h"
#include "scene/world_builder.h"
#include "test_helpers.h"

using namespace partsim;

namespace {
const char* kGravityOnly = R"(
[scene]
name = "plain"
duration = 1.0
[render]
width = 96
height = 64
[[particles]]
count = 500
[[force]]
type = "gravity"
)";
}  // namespace

TEST(Effects, AGravityOnlySceneBuildsAndRunsNothingElse) {
  const SceneSpec spec = parseSceneText(kGravityOnly, "plain.toml");
  auto world = buildWorld(spec);
  world->advanceTo(0.5);
  const auto effects = world->effectTimings();
  ASSERT_EQ(effects.size(), 2u);  // the integrator and gravity: no springs, colliders, emitters
  EXPECT_EQ(effects[0].kind, "integrator");
  EXPECT_EQ(effects[1].name, "gravity");
  EXPECT_GT(effects[1].count, 0);
  EXPECT_FALSE(world->particles.contactsEnabled);  // the resting-contact loop never ran
  EXPECT_TRUE(world->colliders.empty());
  EXPECT_TRUE(world->emitters.empty());
  EXPECT_EQ(world->trails, nullptr);  // no trail history kept
  EXPECT_EQ(world->flow, nullptr);

  Frame frame;
  world->fillFrame(frame);
  EXPECT_TRUE(frame.meshes.empty());
  EXPECT_TRUE(frame.trails.empty());
  EXPECT_TRUE(frame.spheres.empty());
  EXPECT_TRUE(frame.boxes.empty());
  EXPECT_TRUE(frame.planes.empty());
  Renderer renderer(spec.render, spec.camera);
  renderer.render(frame);
  for (const auto& p : renderer.passStats()) {
    if (p.name == "meshes" || p.name == "trails" || p.name == "spheres" || p.name == "surfaces" ||
        p.name == "translucent") {
      EXPECT_EQ(p.frames, 0) << p.name;
      EXPECT_FALSE(p.created) << p.name << ": its shaders and buffers were made anyway";
    }
    if (p.name == "particles") {
      EXPECT_EQ(p.frames, 1);
    }
  }
}

TEST(Effects, DeclaredEffectsEachAppearOnceInTheSummary) {
  const testutil::CliResult r = testutil::run("simulate " + std::string(PARTSIM_SOURCE_DIR) +
                                              "/scenes/fountain.toml --duration 0.5 -q");
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* declared :
       {"force      gravity", "force      drag", "collider   plane", "emitter"})
    EXPECT_NE(r.out.find(declared), std::string::npos) << declared << "\n" << r.out;
  for (const char* undeclared : {"springs", "sphere", "attraction", "field", "cloth"})
    EXPECT_EQ(r.out.find(undeclared), std::string::npos) << undeclared << "\n" << r.out;
}
