// test_cli.cpp — the command line of CONTRACT.md end to end, by running the binary:
// render (PNG frames + MP4 decoded back), simulate --trace, check, diff, exit statuses,
// bad input that leaves nothing behind, Ctrl-C clean-up.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <sstream>

#include "io/png.h"
#include "io/video_sink.h"
#include "test_helpers.h"

using namespace partsim;
using namespace testutil;
namespace fs = std::filesystem;

namespace {

// 160x120, 10 frames: a pinned red ball at the camera target, a pinned green one off-centre,
// and a falling blue one.
const char* kSmokeScene = R"(
[scene]
name = "smoke"
duration = 0.3
fps = 30
[solver]
integrator = "rk4"
dt = 0.01
[camera]
eye = [0.0, 1.0, 4.0]
target = [0.0, 1.0, 0.0]
fov = 45.0
[render]
width = 160
height = 120
background = [0.0, 0.0, 0.0]
[[particle]]
position = [0.0, 1.0, 0.0]
radius = 0.12
color = [1.0, 0.0, 0.0]
pinned = true
[[particle]]
position = [0.9, 1.4, 0.0]
radius = 0.1
color = [0.0, 1.0, 0.0]
pinned = true
[[particle]]
position = [-0.8, 1.5, 0.0]
radius = 0.08
color = [0.0, 0.0, 1.0]
[[force]]
type = "gravity"
)";

// Where the camera of kSmokeScene projects a world point (row 0 = top), with glm as the
// renderer does.
glm::vec2 project(glm::vec3 p, int w, int h) {
  const glm::mat4 view = glm::lookAt(glm::vec3(0, 1, 4), glm::vec3(0, 1, 0), glm::vec3(0, 1, 0));
  const glm::mat4 proj = glm::perspective(glm::radians(45.0f), float(w) / float(h), 0.05f, 200.0f);
  const glm::vec4 c = proj * view * glm::vec4(p, 1.0f);
  return {(c.x / c.w + 1.0f) * 0.5f * float(w), (1.0f - c.y / c.w) * 0.5f * float(h)};
}

// Centroid of the pixels where channel `ch` dominates the other two by `margin`.
glm::vec2 centroidOf(const Image& img, int ch, int margin, int* count) {
  double sx = 0, sy = 0;
  int n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const auto* p = img.pixel(x, y);
      if (p[ch] > p[(ch + 1) % 3] + margin && p[ch] > p[(ch + 2) % 3] + margin)
        sx += x + 0.5, sy += y + 0.5, ++n;
    }
  *count = n;
  return n ? glm::vec2(sx / n, sy / n) : glm::vec2(-1, -1);
}

bool leftovers(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.find("partsim-") != std::string::npos || n.find(".tmp") != std::string::npos) return true;
  }
  return false;
}

}  // namespace

TEST(CliRender, SmokeFramesAndVideoDecodeBackWithParticlesWhereTheCameraProjectsThem) {
  const fs::path dir = freshDir("render_smoke");
  const std::string scene = writeFile(dir / "smoke.toml", kSmokeScene);
  const CliResult r = run("render " + scene + " -o " + (dir / "out").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.out;
  // The summary names every stage.
  for (const char* stage : {"simulate", "render", "read-back", "png", "encode", "10 frames"})
    EXPECT_NE(r.out.find(stage), std::string::npos) << stage << "\n" << r.out;

  // round(0.3 × 30) + 1 = 10 frames, named frame_00000.png ... frame_00009.png.
  for (int k = 0; k < 10; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d.png", k);
    ASSERT_TRUE(fs::exists(dir / "out" / name)) << name;
  }
  EXPECT_FALSE(fs::exists(dir / "out" / "frame_00010.png"));
  EXPECT_FALSE(leftovers(dir / "out"));

  const Image f0 = readPng((dir / "out" / "frame_00000.png").string());
  ASSERT_EQ(f0.width, 160);
  ASSERT_EQ(f0.height, 120);
  // Not blank: the ground and the balls cover a good part of the picture.
  int nonBackground = 0;
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) {
      const auto* p = f0.pixel(x, y);
      nonBackground += (p[0] + p[1] + p[2]) > 30;
    }
  EXPECT_GT(nonBackground, 160 * 120 / 5);

  // The red ball is at the image centre, the green one where the camera projects it.
  int n = 0;
  const glm::vec2 red = centroidOf(f0, 0, 60, &n);
  EXPECT_GT(n, 20);
  const glm::vec2 redWant = project({0, 1, 0}, 160, 120);
  EXPECT_NEAR(red.x, redWant.x, 2.0);
  EXPECT_NEAR(red.y, redWant.y, 2.0);
  const glm::vec2 green = centroidOf(f0, 1, 60, &n);
  EXPECT_GT(n, 10);
  const glm::vec2 greenWant = project({0.9f, 1.4f, 0}, 160, 120);
  EXPECT_NEAR(green.x, greenWant.x, 2.0);
  EXPECT_NEAR(green.y, greenWant.y, 2.0);
  // Rows are upright: the green ball (higher in the world) is in the upper half.
  EXPECT_LT(green.y, 60.0f);

  // The blue ball falls: by the last frame (t = 0.3 s) it dropped g t²/2 = 0.44 m.
  const Image f9 = readPng((dir / "out" / "frame_00009.png").string());
  const glm::vec2 blue0 = centroidOf(f0, 2, 60, &n);
  const glm::vec2 blue9 = centroidOf(f9, 2, 60, &n);
  const glm::vec2 blueWant = project({-0.8f, 1.5f - 0.5f * 9.81f * 0.09f, 0}, 160, 120);
  EXPECT_NEAR(blue9.y, blueWant.y, 2.0);
  EXPECT_GT(blue9.y, blue0.y + 5);

  // The MP4: H.264, yuv420p, right size, frame count and rate, faststart, same picture.
  Image decoded;
  const VideoInfo v = probeVideo((dir / "out" / "smoke.mp4").string(), 0, &decoded);
  EXPECT_EQ(v.codec, "h264");
  EXPECT_EQ(v.pixelFormat, "yuv420p");
  EXPECT_EQ(v.width, 160);
  EXPECT_EQ(v.height, 120);
  EXPECT_EQ(v.frames, 10);
  EXPECT_NEAR(v.fps, 30.0, 1e-6);
  EXPECT_TRUE(v.faststart);
  ASSERT_EQ(decoded.width, 160);
  const glm::vec2 redVideo = centroidOf(decoded, 0, 40, &n);
  EXPECT_NEAR(redVideo.x, redWant.x, 2.0);
  EXPECT_NEAR(redVideo.y, redWant.y, 2.0);
}

TEST(CliRender, SizeAndFpsOverridesAndOddSizesArePadded) {
  const fs::path dir = freshDir("render_odd");
  const std::string scene = writeFile(dir / "smoke.toml", kSmokeScene);
  const CliResult r = run("render " + scene + " -o " + (dir / "out").string() +
                          " --size 161x121 --fps 10 --duration 0.5 --quiet");
  ASSERT_EQ(r.status, 0) << r.out;
  const Image f = readPng((dir / "out" / "frame_00005.png").string());
  EXPECT_EQ(f.width, 161);  // the PNGs keep the requested size
  EXPECT_EQ(f.height, 121);
  EXPECT_FALSE(fs::exists(dir / "out" / "frame_00006.png"));  // round(0.5 × 10) + 1 = 6
  const VideoInfo v = probeVideo((dir / "out" / "smoke.mp4").string());
  EXPECT_EQ(v.width, 162);  // yuv420p needs even sizes: padded by one pixel
  EXPECT_EQ(v.height, 122);
  EXPECT_EQ(v.frames, 6);
  EXPECT_NEAR(v.fps, 10.0, 1e-6);
}

TEST(CliRender, NoPngAndNoVideoFlags) {
  const fs::path dir = freshDir("render_flags");
  const std::string scene = writeFile(dir / "smoke.toml", kSmokeScene);
  ASSERT_EQ(run("render " + scene + " -o " + (dir / "a").string() + " --no-video -q").status, 0);
  EXPECT_TRUE(fs::exists(dir / "a" / "frame_00000.png"));
  EXPECT_FALSE(fs::exists(dir / "a" / "smoke.mp4"));
  ASSERT_EQ(run("render " + scene + " -o " + (dir / "b").string() + " --no-png -q").status, 0);
  EXPECT_FALSE(fs::exists(dir / "b" / "frame_00000.png"));
  EXPECT_TRUE(fs::exists(dir / "b" / "smoke.mp4"));
}

TEST(CliSimulate, TraceFormatOrderAndAnalyticValues) {
  const fs::path dir = freshDir("simulate_trace");
  const std::string scene = writeFile(dir / "smoke.toml", kSmokeScene);
  const std::string trace = (dir / "t.csv").string();
  const CliResult r = run("simulate " + scene + " --trace " + trace + " --quiet");
  ASSERT_EQ(r.status, 0) << r.out;
  std::istringstream in(readFile(trace));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t,id,x,y,z,vx,vy,vz");
  int rows = 0;
  while (std::getline(in, line)) {
    double t, x, y, z, vx, vy, vz;
    unsigned long id;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lu,%lf,%lf,%lf,%lf,%lf,%lf", &t, &id, &x, &y, &z, &vx,
                          &vy, &vz),
              8)
        << line;
    const int frame = rows / 3;
    EXPECT_EQ(id, static_cast<unsigned long>(rows % 3)) << "rows of a frame ordered by id";
    EXPECT_DOUBLE_EQ(t, frame / 30.0);
    if (id == 2) {  // free fall under rk4 is exact up to rounding
      EXPECT_NEAR(y, 1.5 - 0.5 * 9.81 * t * t, 1e-12) << line;
      EXPECT_NEAR(vy, -9.81 * t, 1e-12) << line;
    } else {
      EXPECT_EQ(vy, 0.0);  // pinned
    }
    ++rows;
  }
  EXPECT_EQ(rows, 3 * 10);
  // Numbers carry 17 significant digits, so they round-trip the double.
  EXPECT_NE(readFile(trace).find("0.033333333333333333"), std::string::npos);
}

TEST(CliSimulate, EmitterTracesAreByteIdenticalAcrossRunsAndChangeWithTheSeed) {
  const fs::path dir = freshDir("simulate_determinism");
  const std::string scene =
      writeFile(dir / "f.toml", readFile(fs::path(PARTSIM_SOURCE_DIR) / "scenes/fountain.toml"));
  const std::string a = (dir / "a.csv").string(), b = (dir / "b.csv").string(),
                    c = (dir / "c.csv").string();
  ASSERT_EQ(run("simulate " + scene + " --duration 1 --trace " + a + " -q").status, 0);
  ASSERT_EQ(run("simulate " + scene + " --duration 1 --trace " + b + " -q").status, 0);
  ASSERT_EQ(run("simulate " + scene + " --duration 1 --seed 99 --trace " + c + " -q").status, 0);
  const std::string ta = readFile(a);
  EXPECT_GT(ta.size(), 100000u);
  EXPECT_EQ(ta, readFile(b));
  EXPECT_NE(ta, readFile(c));
}

TEST(CliCheck, ValidSceneExitsZeroAndDescribesIt) {
  const CliResult r = run("check " + std::string(PARTSIM_SOURCE_DIR) + "/scenes/fountain.toml");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("valid scene \"fountain\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("301 frames"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("cg "), std::string::npos) << r.out;  // not implicit-euler: no CG line
}

TEST(CliCheck, AnImplicitSceneShowsItsCgSettings) {
  // scenes/cloth.toml sets cg_tolerance 1e-4 and cg_max_iterations 400; the preconditioner
  // and the warm start are the defaults.
  const CliResult r = run("check " + std::string(PARTSIM_SOURCE_DIR) + "/scenes/cloth.toml");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("cg         to 0.0001 relative residual (at most 400 iterations), "
                       "hybrid preconditioner, warm start"),
            std::string::npos)
      << r.out;
}

TEST(CliErrors, BadInputExitsTwoWithAClearMessage) {
  const fs::path dir = freshDir("cli_errors");
  const std::string bad = writeFile(dir / "bad.toml", "[scene]\nname = \"x\"\nfps = -3\n");
  CliResult r = run("check " + bad);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("bad.toml:3:7: [scene] fps"), std::string::npos) << r.out;
  r = run("render " + bad + " -q");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(run("check " + (dir / "missing.toml").string()).status, 2);
  EXPECT_EQ(run("render").status, 2);             // missing argument
  EXPECT_EQ(run("frobnicate x.toml").status, 2);  // unknown subcommand
  const std::string ok = writeFile(dir / "ok.toml", kSmokeScene);
  EXPECT_EQ(run("render " + ok + " --bogus-flag").status, 2);
  r = run("render " + ok + " --size 0x10 -q");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--size"), std::string::npos) << r.out;
  EXPECT_EQ(run("render " + ok + " --size big -q").status, 2);
  EXPECT_EQ(run("simulate " + ok + " --dt -1 -q").status, 2);
  EXPECT_EQ(run("simulate " + ok + " --integrator rk5 -q").status, 2);
  EXPECT_EQ(run("--help").status, 0);
  EXPECT_EQ(run("render --help").status, 0);
}

TEST(CliErrors, UnwritableOutputFolderExitsTwoAndCreatesNothing) {
  const fs::path dir = freshDir("cli_unwritable");
  const std::string ok = writeFile(dir / "ok.toml", kSmokeScene);
  writeFile(dir / "afile", "x");  // a folder cannot be made under a regular file
  const CliResult r = run("render " + ok + " -o " + (dir / "afile" / "out").string() + " -q");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("output folder"), std::string::npos) << r.out;
  const CliResult t =
      run("simulate " + ok + " --trace " + (dir / "nodir" / "t.csv").string() + " -q");
  EXPECT_EQ(t.status, 2) << t.out;
  EXPECT_FALSE(fs::exists(dir / "nodir"));
}

TEST(CliErrors, AFailedRunLeavesTheEarlierOutputUntouched) {
  const fs::path dir = freshDir("cli_failed_run");
  const std::string ok = writeFile(dir / "ok.toml", kSmokeScene);
  ASSERT_EQ(run("render " + ok + " -o " + (dir / "out").string() + " -q").status, 0);
  const std::string before = readFile(dir / "out" / "frame_00003.png");
  // Same scene name, but it blows up: a stiff spring under explicit Euler with a big step.
  const std::string unstable = writeFile(dir / "unstable.toml", R"(
[scene]
name = "smoke"
duration = 1.0
[solver]
integrator = "euler"
dt = 0.01
[render]
width = 64
height = 48
[[particle]]
position = [0.0, 1.0, 0.0]
pinned = true
[[particle]]
position = [0.5, 1.0, 0.0]
mass = 0.01
[[spring]]
a = 0
b = 1
ks = 100000.0
rest = 0.2
)");
  const CliResult r = run("render " + unstable + " -o " + (dir / "out").string() + " -q");
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_NE(r.out.find("unstable"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("particle 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("springs"), std::string::npos) << r.out;
  EXPECT_EQ(readFile(dir / "out" / "frame_00003.png"), before);
  EXPECT_FALSE(fs::exists(dir / "out" / "frame_00010.png"));
  EXPECT_FALSE(leftovers(dir / "out"));
}

// A blow-up on the simulation thread (app/pipeline.cpp SimulationThread) at a known frame:
// a particle falls from rest under g = 9.81, so its speed g t first exceeds max_speed = 4 at
// frame ceil(4 · 30 / 9.81) = 13 (t = 13/30 s), while earlier frames are already rendered and
// being written. The run exits 3 naming that time, with the same message as the serial loop
// (PARTSIM_SIM_THREAD=0), and leaves no half-written output: neither the new output folder
// nor the trace exists afterwards.
TEST(CliErrors, ABlowUpOnTheSimulationThreadStopsAtItsFrameAndLeavesNoOutput) {
  const fs::path dir = freshDir("cli_sim_thread_fault");
  const std::string scene = writeFile(dir / "fall.toml", R"(
[scene]
name = "fall"
duration = 2.0
fps = 30
[solver]
integrator = "symplectic-euler"
dt = 0.001
max_speed = 4.0
[render]
width = 96
height = 64
[[particle]]
position = [0.0, 50.0, 0.0]
[[particle]]
position = [-0.5, 1.0, 0.0]
pinned = true
[[particle]]
position = [0.5, 1.0, 0.0]
pinned = true
[[force]]
type = "gravity"
g = [0.0, -9.81, 0.0]
)");
  std::string messages[2];
  for (int serial = 0; serial < 2; ++serial) {
    const fs::path out = dir / (serial ? "serial" : "threaded");
    const fs::path trace = dir / (serial ? "serial.csv" : "threaded.csv");
    const CliResult r =
        run("render " + scene + " -q -o " + out.string() + " --trace " + trace.string(),
            serial ? "PARTSIM_SIM_THREAD=0" : "");
    EXPECT_EQ(r.status, 3) << r.out;
    EXPECT_NE(r.out.find("unstable"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("t = 0.433333"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("particle 0"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(out)) << "a failed render left " << out;
    EXPECT_FALSE(fs::exists(trace)) << "a failed render left " << trace;
    EXPECT_FALSE(leftovers(dir));
    messages[serial] = r.out;
  }
  EXPECT_EQ(messages[0], messages[1]);
}

TEST(CliErrors, CtrlCRemovesPartialOutput) {
  const fs::path dir = freshDir("cli_interrupt");
  const std::string scene =
      writeFile(dir / "long.toml",
                std::string(kSmokeScene) + "\n");  // reuse, made long and larger by flags below
  const fs::path out = dir / "out";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string o = out.string();
    execl(PARTSIM_EXE, PARTSIM_EXE, "render", scene.c_str(), "-o", o.c_str(), "--duration", "600",
          "--size", "320x240", "-q", static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until frames are being produced, then interrupt.
  for (int i = 0; i < 200 && !fs::exists(out); ++i) usleep(20000);
  usleep(700000);
  kill(pid, SIGINT);
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 128 + SIGINT);
  // The run created the folder, so nothing of it is left.
  EXPECT_FALSE(fs::exists(out)) << "interrupted render left " << out;
}

TEST(CliDiff, MetricsLineThresholdsAndExitStatus) {
  const fs::path dir = freshDir("cli_diff");
  Image a(40, 30), b(40, 30);
  for (std::size_t i = 0; i < a.rgba.size(); ++i) a.rgba[i] = b.rgba[i] = 100;
  writePng((dir / "a.png").string(), a);
  writePng((dir / "same.png").string(), b);
  b.pixel(3, 4)[1] = 160;  // one channel of one pixel off by 60
  writePng((dir / "b.png").string(), b);

  CliResult r = run("diff " + (dir / "a.png").string() + " " + (dir / "same.png").string());
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("psnr=inf"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rmse=0.000"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("max=0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("differing=0"), std::string::npos) << r.out;

  r = run("diff " + (dir / "a.png").string() + " " + (dir / "b.png").string() + " --diff " +
          (dir / "d.png").string());
  EXPECT_EQ(r.status, 1) << r.out;
  // MSE = 60² / (3 · 1200) = 1: rmse 1, psnr = 10 log10(255²) = 48.13 dB.
  EXPECT_NE(r.out.find("psnr=48.13"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rmse=1.000"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("max=60"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("differing=1"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir / "d.png"));
  // Within thresholds when allowed.
  EXPECT_EQ(run("diff " + (dir / "a.png").string() + " " + (dir / "b.png").string() +
                " --max-differing 1")
                .status,
            0);
  EXPECT_EQ(
      run("diff " + (dir / "a.png").string() + " " + (dir / "b.png").string() + " --threshold 60")
          .status,
      0);
  EXPECT_EQ(run("diff " + (dir / "a.png").string() + " " + (dir / "b.png").string() +
                " --max-differing 0.1%")
                .status,
            0);  // 1 of 1200 pixels = 0.083 %
  EXPECT_EQ(run("diff " + (dir / "a.png").string() + " " + (dir / "nope.png").string()).status, 2);
}

TEST(CliSimulate, CompareLanesRunEachIntegratorAndTraceUniqueOrderedIds) {
  const fs::path dir = freshDir("simulate_lanes");
  const std::string trace = (dir / "t.csv").string();
  const CliResult r = run("simulate " + std::string(PARTSIM_SOURCE_DIR) +
                          "/scenes/orbit-compare.toml --duration 4 --trace " + trace + " -q");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("euler | rk4 | verlet"), std::string::npos) << r.out;
  std::istringstream in(readFile(trace));
  std::string line;
  std::getline(in, line);
  int rows = 0;
  double lastT = -1;
  unsigned long lastId = 0;
  std::vector<double> radius(6, 0.0);
  while (std::getline(in, line)) {
    double t, x, y, z;
    unsigned long id;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lu,%lf,%lf,%lf", &t, &id, &x, &y, &z), 5);
    if (t == lastT) {
      EXPECT_GT(id, lastId) << "ids ascending within a frame";
    }
    lastT = t;
    lastId = id;
    ASSERT_LT(id, 6u);  // 2 particles × 3 lanes: id = particle · 3 + lane
    radius[id] = std::hypot(x, z);
    ++rows;
  }
  EXPECT_EQ(rows, 6 * 121);
  // After two periods: euler's planet (id 3 = particle 1, lane 0) has spiralled out; rk4's
  // and verlet's are still on the r = 0.8 m circle.
  EXPECT_GT(radius[3], 1.2);
  EXPECT_NEAR(radius[4], 0.8, 0.01);
  EXPECT_NEAR(radius[5], 0.8, 0.01);
}
