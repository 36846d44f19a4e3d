// A moving camera: [[camera.key]] keyframes (cubic Hermite with Catmull–Rom tangents) and
// [camera] orbit_speed (render/camera.h cameraAt), checked against their definitions, and in
// rendered frames: at a key's time the picture is the still camera's at that key.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "render/camera.h"
#include "test_helpers.h"

namespace fs = std::filesystem;

namespace partsim {
namespace {

CameraSpec threeKeys() {
  CameraSpec c;
  c.keys = {{0.0, {0, 2, 6}, {0, 1, 0}, 45},
            {1.0, {4, 3, 4}, {0, 1, 0}, 40},
            {3.0, {6, 2, 0}, {1, 1, 0}, 30}};
  return c;
}

void expectNear(const Vec3f& a, const Vec3f& b, double tol) {
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k], b[k], tol) << "component " << k;
}

TEST(CameraPath, PassesThroughEveryKeyAndHoldsBeforeAndAfter) {
  const CameraSpec c = threeKeys();
  for (const CameraKey& k : c.keys) {
    const CameraSpec at = cameraAt(c, k.t);
    expectNear(at.eye, k.eye, 1e-6);
    expectNear(at.target, k.target, 1e-6);
    EXPECT_NEAR(at.fovDeg, k.fovDeg, 1e-5);
  }
  expectNear(cameraAt(c, -1.0).eye, c.keys.front().eye, 0.0);
  expectNear(cameraAt(c, 9.0).eye, c.keys.back().eye, 0.0);
}

// C¹: the speed just before an inner key equals the speed just after it, and equals the
// Catmull–Rom tangent (p2 − p0) / (t2 − t0); at the first and last key the camera is at rest.
TEST(CameraPath, IsSmoothAtInnerKeysAndEasesAtTheEnds) {
  const CameraSpec c = threeKeys();
  const double h = 1e-3;  // float positions: differences of ~1e-7 m over h
  for (int k = 0; k < 3; ++k) {
    const double before = (cameraAt(c, 1.0).eye[k] - cameraAt(c, 1.0 - h).eye[k]) / h;
    const double after = (cameraAt(c, 1.0 + h).eye[k] - cameraAt(c, 1.0).eye[k]) / h;
    const double catmullRom = (c.keys[2].eye[k] - c.keys[0].eye[k]) / 3.0;
    EXPECT_NEAR(before, catmullRom, 1e-2) << k;
    EXPECT_NEAR(after, catmullRom, 1e-2) << k;
    EXPECT_NEAR((cameraAt(c, h).eye[k] - cameraAt(c, 0.0).eye[k]) / h, 0.0, 1e-2) << k;
    EXPECT_NEAR((cameraAt(c, 3.0).eye[k] - cameraAt(c, 3.0 - h).eye[k]) / h, 0.0, 1e-2) << k;
  }
}

// Rodrigues about up = +y: eye − target = (0, 1, 6) turned by 90° is (6, 1, 0); the distance
// to the target is kept at every time, and a full turn comes back.
TEST(CameraPath, OrbitTurnsTheEyeAboutTheTargetAroundUp) {
  CameraSpec c;  // eye (0, 2, 6), target (0, 1, 0), up +y
  c.orbitDegPerSec = 90.0f;
  expectNear(cameraAt(c, 1.0).eye, {6, 2, 0}, 1e-5);
  expectNear(cameraAt(c, 4.0).eye, c.eye, 1e-5);
  for (double t : {0.3, 1.7, 2.9}) {
    const Vec3f e = cameraAt(c, t).eye;
    EXPECT_NEAR(std::hypot(e[0], e[1] - 1.0, e[2]), std::hypot(0.0, 1.0, 6.0), 1e-5) << t;
  }
  EXPECT_FALSE(CameraSpec{}.moves());
  EXPECT_TRUE(c.moves());
}

TEST(CameraPath, FollowMovesTheCameraWithTheParticle) {
  CameraSpec c;  // eye (0, 2, 6), target (0, 1, 0)
  c.follow = 0;
  const float p[3] = {3.0f, 0.5f, -2.0f};
  const CameraSpec at = cameraAt(c, 1.0, p);
  expectNear(at.target, {3.0f, 0.5f, -2.0f}, 0.0);
  expectNear(at.eye, {3.0f, 1.5f, 4.0f}, 1e-6);  // the offset (0, 1, 6) kept
  expectNear(cameraAt(c, 1.0).eye, c.eye, 0.0);  // no position: not followed
}

// A lone particle flying at constant speed, no ground: followed, every frame is the same
// picture; not followed, it moves across the frame.
TEST(CameraPath, AFollowedParticleStaysPutInThePicture) {
  const fs::path d = testutil::freshDir("camera_follow");
  const std::string scene = R"([scene]
name = "fly"
duration = 1.0
fps = 30
[render]
width = 96
height = 64
ground = false
[[particle]]
position = [-1.0, 1.0, 0.0]
velocity = [2.0, 0.5, -1.0]
radius = 0.3
)";
  auto frames = [&](const std::string& name, const std::string& camera) {
    const std::string file = testutil::writeFile(d / (name + ".toml"), scene + camera);
    const auto r = testutil::run("render " + file + " --no-video -q -o " + (d / name).string());
    EXPECT_EQ(r.status, 0) << r.out;
    return std::make_pair(testutil::readFile(d / name / "frame_00000.png"),
                          testutil::readFile(d / name / "frame_00030.png"));
  };
  const auto followed = frames("followed", "[camera]\nfollow = 0\n");
  EXPECT_EQ(followed.first, followed.second);
  const auto still = frames("still", "");
  EXPECT_NE(still.first, still.second);
  const std::string bad = testutil::errorOf(
      testutil::kHead + "[camera]\nfollow = 2\n[[particle]]\nposition = [0, 1, 0]\n");
  EXPECT_NE(bad.find(":4:"), std::string::npos) << bad;
  EXPECT_NE(bad.find("0 to 0, got 2"), std::string::npos) << bad;
}

const std::string kScene = R"([scene]
name = "cam"
duration = 1.0
fps = 30
[render]
width = 96
height = 64
[[particle]]
position = [0.0, 1.0, 0.0]
radius = 0.3
[[particle]]
position = [1.0, 0.5, -0.5]
radius = 0.2
)";

std::string renderFrame(const fs::path& dir, const std::string& camera, int frame) {
  const std::string scene = testutil::writeFile(dir / "s.toml", kScene + camera);
  const auto r = testutil::run("render " + scene + " --no-video -q -o " + (dir / "out").string() +
                               " --frames " + std::to_string(frame) + ":" + std::to_string(frame));
  EXPECT_EQ(r.status, 0) << r.out;
  return testutil::readFile(dir / "out" / ("frame_000" + std::to_string(frame) + ".png"));
}

// At t = 1 s (frame 30) the keyed camera is exactly at its second key: the frame is the same
// picture, byte for byte, as a still camera there; halfway (frame 15) it is neither end.
TEST(CameraPath, AFrameAtAKeysTimeIsTheStillCamerasPicture) {
  const fs::path d = testutil::freshDir("camera_path");
  const std::string keys =
      "[camera]\n[[camera.key]]\nt = 0.0\neye = [0.0, 2.0, 6.0]\ntarget = [0.0, 1.0, 0.0]\n"
      "[[camera.key]]\nt = 1.0\neye = [5.0, 3.0, 2.0]\ntarget = [0.5, 0.8, 0.0]\nfov = 35\n";
  const std::string still = "[camera]\neye = [5.0, 3.0, 2.0]\ntarget = [0.5, 0.8, 0.0]\nfov = 35\n";
  const std::string start = "[camera]\neye = [0.0, 2.0, 6.0]\ntarget = [0.0, 1.0, 0.0]\n";
  fs::create_directories(d / "a");
  fs::create_directories(d / "b");
  fs::create_directories(d / "c");
  EXPECT_EQ(renderFrame(d / "a", keys, 30), renderFrame(d / "b", still, 30));
  const std::string middle = renderFrame(d / "a", keys, 15);
  EXPECT_NE(middle, renderFrame(d / "b", still, 15));
  EXPECT_NE(middle, renderFrame(d / "c", start, 15));
}

TEST(CameraPath, KeysAreValidatedWithFileLineColumn) {
  const std::string head = testutil::kHead + "[camera]\n";
  const std::string k0 = "[[camera.key]]\nt = 1.0\neye = [0, 2, 6]\ntarget = [0, 1, 0]\n";
  const std::string back = testutil::errorOf(
      head + k0 + "[[camera.key]]\nt = 0.5\neye = [1, 2, 6]\ntarget = [0, 1, 0]\n");
  EXPECT_NE(back.find(":9:"), std::string::npos) << back;
  EXPECT_NE(back.find("after the previous key's t = 1"), std::string::npos) << back;
  const std::string noEye =
      testutil::errorOf(head + "[[camera.key]]\nt = 0.0\ntarget = [0, 1, 0]\n");
  EXPECT_NE(noEye.find("missing required key 'eye'"), std::string::npos) << noEye;
  const std::string same =
      testutil::errorOf(head + "[[camera.key]]\nt = 0.0\neye = [0, 1, 0]\ntarget = [0, 1, 0]\n");
  EXPECT_NE(same.find("same point"), std::string::npos) << same;
  const std::string unknown = testutil::errorOf(head + k0 + "fovv = 30\n");
  EXPECT_NE(unknown.find("fovv"), std::string::npos) << unknown;
  const std::string fast = testutil::errorOf(head + "orbit_speed = 5000\n");
  EXPECT_NE(fast.find("orbit_speed"), std::string::npos) << fast;
}

}  // namespace
}  // namespace partsim
