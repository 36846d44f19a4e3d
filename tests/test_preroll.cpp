// test_preroll.cpp — [scene] preroll: m = round(preroll × fps) frames are simulated before
// frame 0 and not output. Frame k of a scene with a preroll is frame k + m of the same scene
// without one, bit for bit (PNG with its trails, trace rows), through `render`, the frame
// cache and `compare`; the key is validated like every other.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "test_helpers.h"

namespace fs = std::filesystem;
using namespace testutil;

namespace {

// An emitter (nothing to see at t = 0) and a thrown ball with a trail; 20 fps.
std::string scene(double duration, const std::string& preroll) {
  return "[scene]\nname = \"pre\"\nduration = " + std::to_string(duration) +
         "\nfps = 20\nseed = 4\n" + preroll + R"(
[render]
width = 96
height = 64
trails = 6
[[emitter]]
position = [0.0, 0.1, 0.0]
direction = [0.0, 1.0, 0.0]
rate = 200.0
speed = 3.0
spread = 20.0
lifetime = 2.0
radius = 0.03
[[particle]]
position = [-1.0, 1.0, 0.0]
velocity = [1.5, 2.0, 0.0]
radius = 0.08
[[force]]
type = "gravity"
)";
}

// Renders `text` into dir/out with a trace (dir/trace.csv); asserts success.
void render(const fs::path& dir, const std::string& text) {
  fs::create_directories(dir);
  const std::string file = writeFile(dir / "s.toml", text);
  const CliResult r = run("render " + file + " --no-video -q -o " + (dir / "out").string() +
                          " --trace " + (dir / "trace.csv").string());
  ASSERT_EQ(r.status, 0) << r.out;
}

// The trace's rows without the header line.
std::string rows(const fs::path& csv) {
  const std::string text = readFile(csv);
  return text.substr(text.find('\n') + 1);
}

// The lines of a CSV file, header first.
std::vector<std::string> lines(const fs::path& csv) {
  std::vector<std::string> out;
  std::istringstream in(readFile(csv));
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

}  // namespace

// Preroll 0.2 s at 20 fps: 4 frames. The 7 frames of 0.3 s are frames 4..10 of the plain
// 0.5 s run — pictures (the ball's trail included: the preroll keeps its history) and trace
// rows (their t too) — and 0.21 s rounds to the same 4 frames.
TEST(Preroll, FrameKIsFrameKPlusMOfTheSceneWithoutIt) {
  const fs::path d = freshDir("preroll_frames");
  render(d / "plain", scene(0.5, ""));
  render(d / "pre", scene(0.3, "preroll = 0.2"));
  render(d / "round", scene(0.3, "preroll = 0.21"));
  for (int k = 0; k <= 6; ++k) {
    const std::string want = readFile(d / "plain" / "out" / frameName(k + 4));
    EXPECT_EQ(readFile(d / "pre" / "out" / frameName(k)), want) << "frame " << k;
    EXPECT_EQ(readFile(d / "round" / "out" / frameName(k)), want) << "frame " << k;
  }
  EXPECT_FALSE(fs::exists(d / "pre" / "out" / frameName(7)));
  // Without the preroll frame 0 shows no jet at all: a different picture.
  EXPECT_NE(readFile(d / "pre" / "out" / frameName(0)),
            readFile(d / "plain" / "out" / frameName(0)));

  const std::string plain = rows(d / "plain" / "trace.csv"), pre = rows(d / "pre" / "trace.csv");
  ASSERT_FALSE(pre.empty());
  ASSERT_GT(plain.size(), pre.size());
  EXPECT_EQ(plain.substr(plain.size() - pre.size()), pre) << "the last 7 frames' rows";
  EXPECT_EQ(pre.rfind("0.20000000000000001,", 0), 0u) << pre.substr(0, 80);  // t of frame 0
}

// The overlay's time line is the simulated time too: with it (--title turns the box on),
// frame 0 after the preroll is still frame 4 of the plain run, "t = 0.20 s" and all.
TEST(Preroll, TheOverlaysTimeIsTheSimulatedTime) {
  const fs::path d = freshDir("preroll_overlay");
  auto frame = [&](const std::string& name, double duration, const std::string& preroll, int k) {
    fs::create_directories(d / name);
    const std::string file = writeFile(d / name / "s.toml", scene(duration, preroll));
    const CliResult r = run("render " + file + " --title T --no-video -q --frames " +
                            std::to_string(k) + " -o " + (d / name / "out").string());
    EXPECT_EQ(r.status, 0) << r.out;
    return readFile(d / name / "out" / frameName(k));
  };
  const std::string pre = frame("pre", 0.3, "preroll = 0.2", 0);
  ASSERT_FALSE(pre.empty());
  EXPECT_EQ(pre, frame("plain", 0.5, "", 4));
}

TEST(Preroll, IsValidatedWithFileLineColumn) {
  const std::string negative = errorOf(kHead + "preroll = -1\n");
  EXPECT_NE(negative.find("bad.toml:3:"), std::string::npos) << negative;
  EXPECT_NE(negative.find("preroll"), std::string::npos) << negative;
  EXPECT_NE(negative.find(">= 0"), std::string::npos) << negative;
  const std::string text = errorOf(kHead + "preroll = \"1 s\"\n");
  EXPECT_NE(text.find("bad.toml:3:"), std::string::npos) << text;
  const std::string huge = errorOf(kHead + "fps = 30\npreroll = 100000\n");  // 3e6 frames
  EXPECT_NE(huge.find("preroll × fps"), std::string::npos) << huge;
  const std::string typo = errorOf(kHead + "prerol = 1\n");
  EXPECT_NE(typo.find("did you mean 'preroll'"), std::string::npos) << typo;
}

// `simulate --cache` runs the preroll and records it; `render --from-cache` draws the same
// frames as a direct render.
TEST(Preroll, TheFrameCacheRecordsItAndDrawsTheSameFrames) {
  const fs::path d = freshDir("preroll_cache");
  render(d / "direct", scene(0.3, "preroll = 0.2"));
  const std::string file = (d / "direct" / "s.toml").string();
  const fs::path cache = d / "cache";
  ASSERT_EQ(run("simulate " + file + " -q --cache " + cache.string()).status, 0);
  EXPECT_NE(readFile(cache / "manifest").find("\npreroll_frames 4\n"), std::string::npos)
      << readFile(cache / "manifest");
  const CliResult r =
      run("render --from-cache " + cache.string() + " --no-video -q -o " + (d / "drawn").string());
  ASSERT_EQ(r.status, 0) << r.out;
  for (int k = 0; k <= 6; ++k)
    EXPECT_EQ(readFile(d / "drawn" / frameName(k)), readFile(d / "direct" / "out" / frameName(k)))
        << "frame " << k;
}

// `compare` reaches frame 0 through the preroll's frames as `render` does: its first row has
// frame 0's time and the steps of frame 4 of the plain run.
TEST(Preroll, CompareStartsAtTheSameFrame) {
  const fs::path d = freshDir("preroll_compare");
  auto compare = [&](const std::string& name, double duration, const std::string& preroll) {
    const std::string file = writeFile(d / (name + ".toml"), scene(duration, preroll));
    const CliResult r = run("compare " + file + " --integrators euler,rk4 --size 96x64 --no-png " +
                            "-q -o " + (d / name).string());
    EXPECT_EQ(r.status, 0) << r.out;
    return lines(d / name / "compare.csv");
  };
  const std::vector<std::string> plain = compare("plain", 0.5, "");
  const std::vector<std::string> pre = compare("pre", 0.3, "preroll = 0.2");
  ASSERT_GT(plain.size(), 9u);
  ASSERT_GT(pre.size(), 1u);
  auto fields = [](const std::string& line) {
    std::vector<std::string> out;
    std::istringstream in(line);
    for (std::string f; std::getline(in, f, ',');) out.push_back(f);
    return out;
  };
  // Rows are frame-major, one per integrator: row 1 is frame 0's euler, plain row 9 frame 4's.
  const std::vector<std::string> first = fields(pre[1]), same = fields(plain[1 + 4 * 2]);
  ASSERT_GT(first.size(), 4u);
  EXPECT_EQ(first[0], "0");
  EXPECT_EQ(first[1], "0.20000000000000001");
  EXPECT_EQ(first[1], same[1]);
  EXPECT_EQ(first[2], "euler");
  EXPECT_EQ(first[4], same[4]) << "steps taken by frame 0";
}
