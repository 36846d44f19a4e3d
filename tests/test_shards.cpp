// test_shards.cpp — rendering that scales out, end to end: shards rendered concurrently from
// one frame cache into one output folder give the PNG bytes of one unsplit `partsim render`,
// and `partsim assemble` of them gives its MP4 bytes; `render --frames A:B` without a cache
// (trails need the history before A) matches too; scripts/render-sharded.sh and the Slurm
// array script (run with the array variables of a stepped array set) reproduce the render, and
// --shard I/N alone draws only its frames; the MP4 does not depend on the CPUs the process
// sees; assemble names every missing range.
#include <gtest/gtest.h>

#include <thread>

#include "io/png.h"
#include "io/png_sink.h"
#include "io/video_sink.h"
#include "test_helpers.h"

using namespace partsim;
using namespace testutil;
namespace fs = std::filesystem;

namespace {

const std::string kExe = PARTSIM_EXE;

// Runs a shell command line; status and output (stdout + stderr).
CliResult shell(const std::string& cmd) {
  CliResult r;
  FILE* p = popen(("(" + cmd + ") 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  return r;
}

std::set<std::string> pngsIn(const fs::path& dir) {
  std::set<std::string> s;
  for (const auto& n : listDir(dir))
    if (n.rfind("frame_", 0) == 0 && fs::path(n).extension() == ".png") s.insert(n);
  return s;
}

// Every frame_*.png of `want` is in `got` with the same bytes (and `got` has no others).
void expectSameFrames(const fs::path& want, const fs::path& got) {
  const auto names = pngsIn(want);
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(pngsIn(got), names);
  int differing = 0;
  for (const auto& n : names)
    if (readFile(want / n) != readFile(got / n)) {
      ADD_FAILURE() << n << " differs between " << want << " and " << got;
      if (++differing > 3) break;
    }
}

bool hasStaging(const fs::path& dir) {
  for (const auto& n : listDir(dir))
    if (n.find("partsim-staging") != std::string::npos || n.find(".tmp") != std::string::npos)
      return true;
  return false;
}

const std::string kFlags = " --size 160x90 --duration 1 --quiet";  // 31 frames

}  // namespace

TEST(Shards, ConcurrentShardsFromOneCacheGiveTheUnsplitFramesAndAssembleGivesItsMp4) {
  const fs::path dir = freshDir("shards_cache");
  const std::string s = scenePath("fountain");
  const fs::path full = dir / "full", shards = dir / "shards", cache = dir / "cache";
  ASSERT_EQ(run("render " + s + kFlags + " -o " + full.string()).status, 0);
  ASSERT_EQ(run("simulate " + s + kFlags + " --cache " + cache.string()).status, 0);

  // Something already in the output folder stays: shards never delete what is not theirs.
  fs::create_directories(shards);
  writeFile(shards / "notes.txt", "mine");
  const std::string render = kExe + " render " + s + kFlags + " --from-cache " + cache.string() +
                             " -o " + shards.string() + " --frames ";
  const CliResult r =
      shell(render + "0:9 & " + render + "10:20 & " + render + "21:30 & wait; echo waited");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_CONTAINS(r.out, "frames 10..20 of 31");
  EXPECT_EQ(readFile(shards / "notes.txt"), "mine");
  EXPECT_FALSE(fs::exists(shards / "fountain.mp4"));  // a range writes no video
  EXPECT_FALSE(hasStaging(shards));
  expectSameFrames(full, shards);

  // A shard rendered again replaces its own frames and keeps the others.
  ASSERT_EQ(shell(render + "5:6").status, 0);
  EXPECT_EQ(pngsIn(shards).size(), 31u);

  const CliResult a =
      run("assemble " + shards.string() + " --scene " + s + " --duration 1 --quiet");
  ASSERT_EQ(a.status, 0) << a.out;
  // libx264 given the same frames with the same settings writes the same bytes (threads
  // follow the core count, so this holds on one machine).
  const std::string mp4 = readFile(full / "fountain.mp4");
  ASSERT_GT(mp4.size(), 1000u);
  EXPECT_TRUE(readFile(shards / "fountain.mp4") == mp4) << "assembled MP4 differs";
  const VideoInfo info = probeVideo((shards / "fountain.mp4").string());
  EXPECT_EQ(info.frames, 31);
  EXPECT_EQ(info.width, 160);

  // Rendering the whole cache (no --frames) is a whole render: frames and the MP4.
  const fs::path whole = dir / "whole";
  ASSERT_EQ(
      run("render " + s + kFlags + " --from-cache " + cache.string() + " -o " + whole.string())
          .status,
      0);
  expectSameFrames(full, whole);
  EXPECT_TRUE(readFile(whole / "fountain.mp4") == mp4);
}

// Without a cache, --frames A:B simulates up to B and draws A..B; trails (springs) need every
// frame's history before A, so this fails if the frames before A were skipped.
TEST(Shards, FramesWithoutACacheMatchTheUnsplitRender) {
  const fs::path dir = freshDir("shards_nocache");
  const std::string s = scenePath("springs");
  const fs::path full = dir / "full", part = dir / "part";
  ASSERT_EQ(run("render " + s + kFlags + " -o " + full.string()).status, 0);
  const CliResult r = run("render " + s + kFlags + " --frames 12:20 -o " + part.string());
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_CONTAINS(r.out, "9 PNG frames 12..20");
  const auto got = pngsIn(part);
  ASSERT_EQ(got.size(), 9u);
  EXPECT_EQ(*got.begin(), "frame_00012.png");
  for (const auto& n : got) EXPECT_TRUE(readFile(full / n) == readFile(part / n)) << n;
  EXPECT_FALSE(fs::exists(part / "springs.mp4"));

  const CliResult out = run("render " + s + kFlags + " --frames 25:31 -o " + part.string());
  EXPECT_EQ(out.status, 2);
  EXPECT_CONTAINS(out.out, "--frames 25:31: outside the scene's frames 0:30");
  EXPECT_EQ(pngsIn(part).size(), 9u);
}

// scripts/render-sharded.sh (background jobs, and GNU parallel where it is installed) and
// docs/slurm-render.sbatch run as the tasks of a stepped array (--array=0-6:2: ids 0, 2, 4, 6)
// reproduce the unsplit render, each frame drawn by exactly one shard; one shard run again
// alone with --shard I/N draws its frames only.
TEST(Shards, ShardedScriptAndSlurmArrayScriptReproduceTheRender) {
  const fs::path dir = freshDir("shards_scripts");
  const std::string s = scenePath("springs");
  const fs::path full = dir / "full";
  ASSERT_EQ(run("render " + s + kFlags + " -o " + full.string()).status, 0);
  const std::string mp4 = readFile(full / "springs.mp4");
  const std::string src = PARTSIM_SOURCE_DIR;
  const std::string flags = " -- --size 160x90 --duration 1";

  std::vector<std::string> runners = {"background"};
  if (shell("command -v parallel").status == 0) runners.push_back("parallel");
  for (const auto& runner : runners) {
    SCOPED_TRACE(runner);
    const fs::path out = dir / ("script_" + runner);
    const CliResult r = shell("PARTSIM=" + kExe + " PARTSIM_SHARD_RUNNER=" + runner + " " + src +
                              "/scripts/render-sharded.sh " + s + " -j 3 -o " + out.string() +
                              " --cache " + (dir / ("cache_" + runner)).string() + flags);
    ASSERT_EQ(r.status, 0) << r.out;
    EXPECT_CONTAINS(r.out, "shard      1 of 3: frames 10..19 of 31");
    expectSameFrames(full, out);
    EXPECT_TRUE(readFile(out / "springs.mp4") == mp4);
  }
  if (runners.size() == 1) std::printf("GNU parallel not installed: its runner was not tested\n");

  // The Slurm array --array=0-6:2: simulate, 4 tasks, assemble.
  const fs::path cache = dir / "slurm_cache", out = dir / "slurm_out";
  ASSERT_EQ(run("simulate " + s + kFlags + " --cache " + cache.string()).status, 0);
  std::string tasks;
  for (int id = 0; id <= 6; id += 2)
    tasks += "SLURM_ARRAY_TASK_ID=" + std::to_string(id) +
             " SLURM_ARRAY_TASK_MIN=0 SLURM_ARRAY_TASK_MAX=6 SLURM_ARRAY_TASK_STEP=2 "
             "SLURM_ARRAY_TASK_COUNT=4 PARTSIM=" +
             kExe + " bash " + src + "/docs/slurm-render.sbatch " + s + " " + cache.string() + " " +
             out.string() + " --size 160x90 --duration 1 & ";
  const CliResult r = shell(tasks + "wait");
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* line : {"0 of 4: frames 0..6 of 31", "1 of 4: frames 7..14 of 31",
                           "2 of 4: frames 15..22 of 31", "3 of 4: frames 23..30 of 31"})
    EXPECT_CONTAINS(r.out, std::string("shard      ") + line);
  ASSERT_EQ(run("assemble " + out.string() + " --scene " + s + " --duration 1 --quiet").status, 0);
  expectSameFrames(full, out);
  EXPECT_TRUE(readFile(out / "springs.mp4") == mp4);

  // A wrong cache path is reported by partsim, naming the flag and the folder.
  const CliResult wrong = shell(
      "SLURM_ARRAY_TASK_ID=0 SLURM_ARRAY_TASK_MIN=0 "
      "SLURM_ARRAY_TASK_MAX=0 PARTSIM=" +
      kExe + " bash " + src + "/docs/slurm-render.sbatch " + s + " " + (dir / "no_cache").string() +
      " " + out.string());
  EXPECT_EQ(wrong.status, 2);
  EXPECT_CONTAINS(wrong.out, "partsim: error: --from-cache " + (dir / "no_cache").string() +
                                 ": no such folder");

  // Shard 2 of 4 alone, into an empty folder: frames 15..22 only, the unsplit render's bytes.
  const fs::path again = dir / "again";
  const CliResult one = run("render " + s + kFlags + " --from-cache " + cache.string() +
                            " --shard 2/4 -o " + again.string());
  ASSERT_EQ(one.status, 0) << one.out;
  std::set<std::string> want;
  for (int k = 15; k <= 22; ++k) want.insert(PngSink::frameName(k));
  EXPECT_EQ(pngsIn(again), want);
  for (const auto& n : want) EXPECT_TRUE(readFile(full / n) == readFile(again / n)) << n;
}

// x264 left to itself takes its thread count from the CPUs it may use (1.5 x cores) and
// encodes differently for each count; the sink fixes the count, so a render pinned to one CPU,
// a render on all of them and an assemble on one CPU write the same MP4 bytes. The settings
// are in the summary and in the options x264 writes into the stream.
TEST(Shards, Mp4BytesDoNotDependOnTheCpusTheProcessSees) {
  if (shell("command -v taskset").status != 0) GTEST_SKIP() << "taskset (util-linux) missing";
  const fs::path dir = freshDir("shards_cpus");
  const std::string s = scenePath("springs");
  const fs::path all = dir / "all", one = dir / "one";
  const CliResult r = run("render " + s + kFlags + " -o " + all.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const std::string settings = "threads=3 lookahead_threads=1 sliced_threads=0";
  EXPECT_CONTAINS(r.out, "libx264 veryfast CRF 20, " + settings);
  const CliResult pinned =
      shell("taskset -c 0 " + kExe + " render " + s + kFlags + " -o " + one.string());
  ASSERT_EQ(pinned.status, 0) << pinned.out;
  const std::string mp4 = readFile(all / "springs.mp4");
  EXPECT_NE(mp4.find(settings), std::string::npos) << "x264's options SEI";
  EXPECT_TRUE(readFile(one / "springs.mp4") == mp4) << "the MP4 pinned to CPU 0 differs";
  const fs::path assembled = dir / "assembled.mp4";
  const CliResult a = shell("taskset -c 0 " + kExe + " assemble " + all.string() + " --scene " + s +
                            " --duration 1 --quiet -o " + assembled.string());
  ASSERT_EQ(a.status, 0) << a.out;
  EXPECT_CONTAINS(a.out, settings);
  EXPECT_TRUE(readFile(assembled) == mp4) << "the MP4 assembled on CPU 0 differs";
  if (std::thread::hardware_concurrency() < 2)
    std::printf("one CPU only: the pinned and unpinned runs saw the same CPUs\n");
}

// Assemble needs frame_00000.png onwards without gaps (and, given --scene, up to its last
// frame); otherwise exit 2 naming every missing range (with --shards N also the shards they
// fall in), and no MP4.
TEST(Shards, AssembleNamesEveryMissingRange) {
  const fs::path dir = freshDir("shards_assemble");
  Image img(32, 18);
  for (auto& b : img.rgba) b = 200;
  for (int k : {0, 1, 3, 4, 8, 10, 11}) writePng((dir / PngSink::frameName(k)).string(), img);
  CliResult r = run("assemble " + dir.string() + " --quiet");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_CONTAINS(r.out, dir.string() + ": 5 of the 12 frames missing: frame_00002.png, " +
                             "frame_00005.png..frame_00007.png, frame_00009.png (");
  EXPECT_FALSE(fs::exists(dir / (dir.filename().string() + ".mp4")));

  // At 10 fps, 1.4 s of the scene is 15 frames: 12..14 are missing too. Six shards of 15
  // frames: 0..1 (complete), 2..4, 5..6, 7..9, 10..11 (complete), 12..14.
  const std::string scene = " --scene " + scenePath("bounce") + " --fps 10 --duration 1.4";
  r = run("assemble " + dir.string() + scene + " --shards 6");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_CONTAINS(r.out, "8 of the 15 frames missing: frame_00002.png, frame_00005.png.." +
                             std::string("frame_00007.png, frame_00009.png, frame_00012.png..") +
                             "frame_00014.png");
  EXPECT_CONTAINS(r.out, "shards with missing frames (of 6): 1,2,3,5 (");
  // --check: the same verdict, and exit 0 once complete, without an MP4.
  EXPECT_EQ(run("assemble " + dir.string() + scene + " --check").status, 2);
  for (int k : {2, 5, 6, 7, 9, 12, 13}) writePng((dir / PngSink::frameName(k)).string(), img);

  // A frame of another size is named too.
  writePng((dir / "frame_00014.png").string(), Image(30, 18));
  EXPECT_EQ(run("assemble " + dir.string() + scene + " --check").status, 0);
  EXPECT_FALSE(fs::exists(dir / "bounce.mp4"));
  r = run("assemble " + dir.string() + scene);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_CONTAINS(r.out, (dir / "frame_00014.png").string() + ": 30x18, the first frame is 32x18");
  EXPECT_FALSE(fs::exists(dir / "bounce.mp4"));

  writePng((dir / "frame_00014.png").string(), img);
  r = run("assemble " + dir.string() + scene + " --quiet -o " + (dir / "b.mp4").string());
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(probeVideo((dir / "b.mp4").string()).frames, 15);
  EXPECT_EQ(run("assemble " + (dir / "nothing").string()).status, 2);
}
