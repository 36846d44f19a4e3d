// test_faults.cpp — hostile input and unlucky runs, end to end (issue 17): scene files that
// crashed toml++ 3.3.0, Ctrl-C and SIGTERM inside a frame, leftovers after SIGKILL, memory
// limits, and the smaller faults (out-of-range seeds and frame counts, a camera that check
// accepted and render refused, huge or NUL-laden names in messages, the instability message).
// Each test states what it asserts; the binary runs as a child with its output in a file.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <functional>
#include <regex>
#include <thread>
#include <vector>

#include "core/error.h"
#include "core/stop_flag.h"
#include "scene/toml_guard.h"
#include "scene/world_builder.h"
#include "test_helpers.h"

using namespace partsim;
using namespace testutil;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

// ---- running the binary as a child ---------------------------------------------------------

struct Child {
  pid_t pid = -1;
  fs::path log;  // its stdout and stderr
};

// The binary under test: PARTSIM_EXE, or $PARTSIM_FAULTS_EXE (to run these tests against
// another build, e.g. one from before a fix).
const char* exe() {
  const char* other = std::getenv("PARTSIM_FAULTS_EXE");
  return other != nullptr && *other != '\0' ? other : PARTSIM_EXE;
}

// Starts `partsim args...` with stdout and stderr in `log`; with `addressSpace` > 0 under
// that RLIMIT_AS (bytes), so that allocations beyond it fail.
Child start(const std::vector<std::string>& args, const fs::path& log, rlim_t addressSpace = 0) {
  Child c;
  c.log = log;
  c.pid = fork();
  if (c.pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    if (addressSpace > 0) {
      const rlimit lim{addressSpace, addressSpace};
      setrlimit(RLIMIT_AS, &lim);
    }
    std::vector<char*> argv{const_cast<char*>(exe())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(exe(), argv.data());
    _exit(127);
  }
  return c;
}

// The shell's view of a finished child: its exit status, or 128 + the signal that killed it.
int shellStatus(int st) { return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st); }

// Waits at most `seconds` for the child; its status, or -1 when it was still running (it is
// then killed with SIGKILL and reaped).
int waitFor(Child& c, double seconds) {
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  int st = 0;
  while (Clock::now() < end) {
    if (waitpid(c.pid, &st, WNOHANG) == c.pid) return shellStatus(st);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(c.pid, SIGKILL);
  waitpid(c.pid, &st, 0);
  return -1;
}

// Sends `signal` and waits at most a second: the status, or -1 (still running; killed).
int stopWith(Child& c, int signal) {
  kill(c.pid, signal);
  return waitFor(c, 1.0);
}

// Runs to the end (at most `seconds`); the status and the output.
CliResult runChild(const std::vector<std::string>& args, const fs::path& log,
                   rlim_t addressSpace = 0, double seconds = 120) {
  Child c = start(args, log, addressSpace);
  CliResult r;
  r.status = waitFor(c, seconds);
  r.out = readFile(log);
  return r;
}

bool waitUntil(const std::function<bool()>& ready, double seconds) {
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end) {
    if (ready()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return ready();
}

// The staging folders (".partsim-staging-...") in `dir`, recursively.
std::vector<std::string> stagingIn(const fs::path& dir) {
  std::vector<std::string> found;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec))
    if (it->path().filename().string().find(".partsim-staging-") != std::string::npos)
      found.push_back(it->path().string());
  return found;
}

// A small scene: one falling particle, 64x48, `extra` appended (more tables or keys).
std::string smallScene(const std::string& name, const std::string& solver = "",
                       const std::string& extra = "") {
  return "[scene]\nname = \"" + name + "\"\nduration = 0.2\nfps = 10\n[solver]\n" + solver +
         "\n[render]\nwidth = 64\nheight = 48\n[[particle]]\nposition = [0.0, 1.0, 0.0]\n"
         "[[force]]\ntype = \"gravity\"\n" +
         extra;
}

// ---- 1. scene files that crashed the parser -----------------------------------------------

// 40 000 dotted parts (80 KB): toml++ 3.3.0 recursed once per part and overflowed the stack
// (exit 139). Now the guard refuses the key before toml++ sees it: exit 2 at its line.
TEST(FaultsParser, DeepDottedKeyExitsTwoNamingItsLine) {
  const fs::path dir = freshDir("faults_deep_key");
  std::string key;
  for (int i = 0; i < 40000; ++i) key += "a.";
  const std::string path =
      writeFile(dir / "deep.toml", "[scene]\nname = \"deep\"\n" + key + "a = 1\n");
  const CliResult r = runChild({"check", path}, dir / "log");
  EXPECT_EQ(r.status, 2) << r.out.substr(0, 2000);
  EXPECT_CONTAINS(r.out, "deep.toml:3:1: ");
  EXPECT_CONTAINS(r.out, "more than 8 parts");
  EXPECT_LT(r.out.size(), 1000u) << "the message echoes the key";
}

TEST(FaultsParser, DeepTableHeaderExitsTwoNamingItsLine) {
  const fs::path dir = freshDir("faults_deep_header");
  std::string key = "scene";
  for (int i = 0; i < 40000; ++i) key += ".b";
  const std::string path = writeFile(dir / "deep.toml", "[[" + key + "]]\nx = 1\n");
  const CliResult r = runChild({"check", path}, dir / "log");
  EXPECT_EQ(r.status, 2) << r.out.substr(0, 2000);
  EXPECT_CONTAINS(r.out, "deep.toml:1:3: ");
}

// The two other inputs that reached toml++ 3.3.0 defects (TOML_UNREACHABLE, an internal
// assertion): a clean exit 2 with file:line:column, whatever the toml++ build.
TEST(FaultsParser, InputsThatHitTomlPlusPlusDefectsExitTwo) {
  const fs::path dir = freshDir("faults_toml_defects");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"[scene]\nname = \"t\"\n[[&orce]]\n", "x.toml:3:3: "},
      {"[scene]\nname = \"t\"\n[[[particle]]\n", "x.toml:3:3: "},        // found by the fuzzer
      {"[scene]\nname = \"t\"\nfps = [1, }]\n", "x.toml:3:11: "},        // found by the fuzzer
      {"[scene]\nname =6\"sphere\"\xCA\x89\n", "x.toml:2:8: "},          // found by the fuzzer
      {"[scene]\nname = \"t\"\nx = [1979-05-27 0 ]\n", "x.toml:3:6: "},  // found by the fuzzer
      {"[scene]\nname = \"t\"\nx = [1979-05-27T\"s\"07:32:00Z]\n", "x.toml:3:17: "},
      {"[scene]\nname = \"t\"\n\"\"\"a \\\n\xC3\xA9\"\"\" = 1\n", "x.toml:4:1: "},
      {"[scene]\nname = \"t\"\nfps = \xCA\x89\n", "x.toml:3:7: "},
      {"[scene]\nname = \"t\"\n\xCA\x89 = 1\n", "x.toml:3:1: "},
      // toml++'s table of Unicode whitespace reaches TOML_UNREACHABLE for U+00E9 here.
      {"[scene]\nname = \"t\"\nx = \"\"\"a \\\n   \xC3\xA9\"\"\"\n", "x.toml:4:4: "},
      {"[scene]\nname = \"t\"\nx = \"\"\"\\\xC3\xA9\"\"\"\n", "x.toml:3:9: "},
  };
  for (const auto& [text, where] : cases) {
    const std::string path = writeFile(dir / "x.toml", text);
    const CliResult r = runChild({"check", path}, dir / "log");
    EXPECT_EQ(r.status, 2) << text << "\n" << r.out;
    EXPECT_CONTAINS(r.out, where);
  }
}

TEST(FaultsParser, FileAndLineSizeLimitsExitTwo) {
  const fs::path dir = freshDir("faults_sizes");
  // A line of 2 MiB (a long name) and a file of 17 MiB (many short lines).
  const std::string longLine =
      writeFile(dir / "line.toml", "[scene]\nname = \"" + std::string(2 << 20, 'a') + "\"\n");
  CliResult r = runChild({"check", longLine}, dir / "log");
  EXPECT_EQ(r.status, 2) << r.out.substr(0, 2000);
  EXPECT_CONTAINS(r.out, "line.toml:2:1: ");
  EXPECT_LT(r.out.size(), 1000u);
  std::string big = "[scene]\nname = \"t\"\n";
  while (big.size() <= (17u << 20)) big += "# a comment line that fills the file up\n";
  const std::string bigFile = writeFile(dir / "big.toml", big);
  r = runChild({"check", bigFile}, dir / "log");
  EXPECT_EQ(r.status, 2) << r.out.substr(0, 2000);
  EXPECT_CONTAINS(r.out, "big.toml:1:1: ");
  // An endless "file": read only up to the limit, then refused.
  r = runChild({"check", "/dev/zero"}, dir / "log", 0, 20);
  EXPECT_EQ(r.status, 2) << r.out.substr(0, 2000);
  EXPECT_CONTAINS(r.out, "/dev/zero:1:1: ");
}

// The guard reads valid TOML to its end (it stops only where TOML's grammar is broken): the
// constructs of the TOML 1.0 specification that decide where keys, strings and brackets are.
TEST(FaultsParser, GuardScansValidTomlToTheEnd) {
  const std::vector<std::string> valid = {
      "a = 1\n",
      "\"quoted key\" = 'v'\n'literal key' = \"\"\"\n\"\"\"\n",
      "a . b . \"c.d\" = 1 # comment\n",
      "[ x . y ]\n[[ z . 'w' ]]\nk = \"\\\"\\u00e9\\\\\"\n",
      "s = \"\"\"\none\ntwo \\\n  three\"\"\"\n",
      "s = \"\"\"\"This,\" she said, \"is just a pointless statement.\"\"\"\"\n",
      "s = '''I [dw]on't need \\d{2} apples'''\nt = ''''That,' she said, 'is still "
      "pointless.''''\n",
      "arr = [\n  1, # one\n  [2, 3],\n  {x = 1, y = {z = [4]}},\n  \"]\",\n]\n",
      "d = 1979-05-27T07:32:00Z\ne = 1979-05-27 07:32:00.999\nf = 07:32:00\ng = -inf\nh = nan\n",
      "n = +1_000\nh = 0xDEAD_beef\no = 0o755\nb = 0b11\nf = -3.14e+10\nt = true\n",
      "c = \"caf\xc3\xa9\" # \xc3\xa9t\xc3\xa9\r\nd = 2\r\n",
      "t = {}\nu = { a = \"\"\"x\"\"\", b = [ ] }\n",
      "\xEF\xBB\xBF"
      "bom = 1\n",
      // every number, boolean, date and time of the specification's examples
      "x = [0, -0, +17, 1_000, 3.14, -0.01, 5e+22, 1e06, -2E-2, 6.626e-34, 224_617.445_991, "
      "inf, +inf, -nan, 0xDEADBEEF, 0xdead_beef, 0o01234567, 0o755, 0b11010110, true, false, "
      "1979-05-27T00:32:00.999999-07:00, 1979-05-27t07:32:00z, 1979-05-27 07:32:00, "
      "1979-05-27, 00:32:00.999999]\n",
  };
  for (const auto& text : valid) {
    const TomlGuardResult g = guardTomlText(text, "valid.toml");
    EXPECT_TRUE(g.complete) << "stopped at byte " << g.stoppedAt << " of:\n" << text;
  }
}

// ---- 2. Ctrl-C and SIGTERM inside a frame ----------------------------------------------

// One frame of 1e9 steps (dt = 1e-9 s at 1 fps): before, the interrupt was seen only between
// frames, so the run ignored Ctrl-C for minutes. Now: exit 130 within a second of SIGINT, and
// the output folder, which the run created, is gone.
TEST(FaultsInterrupt, SigintInsideABillionStepFrameExits130WithinASecond) {
  const fs::path dir = freshDir("faults_sigint_frame");
  const std::string scene =
      writeFile(dir / "slow.toml", smallScene("slow", "integrator = \"euler\"\ndt = 1e-9"));
  const fs::path out = dir / "out";
  Child c = start({"render", scene, "-o", out.string(), "--fps", "1", "--duration", "2", "-q"},
                  dir / "log");
  ASSERT_TRUE(waitUntil([&] { return fs::exists(out); }, 20)) << readFile(dir / "log");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // well inside frame 1's steps
  const auto sent = Clock::now();
  const int status = stopWith(c, SIGINT);
  const double took = std::chrono::duration<double>(Clock::now() - sent).count();
  EXPECT_EQ(status, 130) << "still running 1 s after SIGINT (-1) or another status; log:\n"
                         << readFile(dir / "log");
  EXPECT_LE(took, 1.0);
  EXPECT_FALSE(fs::exists(out)) << "the interrupted render left its output folder";
  EXPECT_CONTAINS(readFile(dir / "log"), "interrupted");
}

// Pairwise attraction between 100 000 particles: one force pass is 5e9 pairs (seconds), and
// the start energy another 5e9. SIGTERM in the middle: exit 143 within a second, no trace.
TEST(FaultsInterrupt, SigtermInsideAnAttractionPassExits143AndWritesNothing) {
  const fs::path dir = freshDir("faults_sigterm_attraction");
  const std::string scene =
      writeFile(dir / "swarm.toml", smallScene("swarm", "",
                                               "[[particles]]\ncount = 100000\n[[force]]\n"
                                               "type = \"attraction\"\nk = 1e-9\n"));
  Child c = start({"simulate", scene, "--trace", (dir / "t.csv").string(), "-q"}, dir / "log");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  EXPECT_EQ(stopWith(c, SIGTERM), 143) << readFile(dir / "log");
  EXPECT_EQ(listDir(dir), (std::set<std::string>{"log", "swarm.toml"}));
}

// Solid particles ([collisions]): one step's contact detection between 200 000 spread-out
// spheres took about 90 s. SIGINT in it: exit 130 within a second.
TEST(FaultsInterrupt, SigintInsideAParticleContactStepExits130WithinASecond) {
  const fs::path dir = freshDir("faults_sigint_contacts");
  const std::string scene =
      writeFile(dir / "solid.toml",
                smallScene("solid", "dt = 0.1",
                           "[collisions]\nparticles = true\n[[particles]]\ncount = 200000\n"
                           "min = [-20.0, 0.0, -20.0]\nmax = [20.0, 20.0, 20.0]\nradius = 0.01\n"));
  Child c = start({"simulate", scene, "-q"}, dir / "log");
  std::this_thread::sleep_for(std::chrono::milliseconds(3000));
  EXPECT_EQ(stopWith(c, SIGINT), 130) << readFile(dir / "log");
}

// The world build polls the stop flag: a request made before it throws InterruptedError
// (exit 128 + the signal) instead of placing 10 million particles.
TEST(FaultsInterrupt, WorldBuildStopsWhenAskedTo) {
  const SceneSpec spec = parseSceneText(kHead + "[[particles]]\ncount = 10000000\n", "big.toml");
  StopFlag stop;
  stop.request(SIGINT);
  try {
    buildLanes(spec, &stop);
    FAIL() << "the build ignored the stop request";
  } catch (const InterruptedError& e) {
    EXPECT_EQ(e.exitCode(), 130);
  }
}

// ---- 3. leftovers ----------------------------------------------------------------------------

// A render killed with SIGKILL leaves its staging folder; the next run into the folder
// removes it (its process is gone), says so on stderr, and leaves no staging behind.
TEST(FaultsLeftovers, StagingOfAKilledRenderIsRemovedByTheNextRun) {
  const fs::path dir = freshDir("faults_sigkill");
  const std::string slow = writeFile(dir / "slow.toml", smallScene("k"));
  const fs::path out = dir / "out";
  Child c = start({"render", slow, "-o", out.string(), "--duration", "600", "-q"}, dir / "log1");
  // Wait for a frame inside the staging folder, then kill.
  ASSERT_TRUE(waitUntil(
      [&] {
        for (const auto& s : stagingIn(out))
          if (fs::exists(fs::path(s) / "frame_00003.png")) return true;
        return false;
      },
      30))
      << readFile(dir / "log1");
  kill(c.pid, SIGKILL);
  EXPECT_EQ(waitFor(c, 10), 128 + SIGKILL);
  ASSERT_EQ(stagingIn(out).size(), 1u) << "SIGKILL should have left the staging folder";

  const std::string quick = writeFile(dir / "quick.toml", smallScene("k"));
  const CliResult r = runChild({"render", quick, "-o", out.string(), "-q"}, dir / "log2");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(stagingIn(out).empty()) << "a staging folder is left in " << out;
  EXPECT_CONTAINS(r.out, "removed the staging folder");
  EXPECT_CONTAINS(r.out, std::to_string(c.pid));
  EXPECT_TRUE(fs::exists(out / "frame_00002.png"));
}

// The same for the frame cache's staging folder beside the cache.
TEST(FaultsLeftovers, CacheStagingOfAKilledSimulateIsRemovedByTheNextRun) {
  const fs::path dir = freshDir("faults_sigkill_cache");
  const std::string scene = writeFile(dir / "s.toml", smallScene("c"));
  const fs::path cache = dir / "cache";
  Child c = start({"simulate", scene, "--cache", cache.string(), "--duration", "3000", "-q"},
                  dir / "log1");
  ASSERT_TRUE(waitUntil([&] { return !stagingIn(dir).empty(); }, 30)) << readFile(dir / "log1");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  kill(c.pid, SIGKILL);
  waitFor(c, 10);
  ASSERT_EQ(stagingIn(dir).size(), 1u);
  const CliResult r = runChild({"simulate", scene, "--cache", cache.string(), "-q"}, dir / "log2");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(stagingIn(dir).empty());
  EXPECT_CONTAINS(r.out, "removed the staging folder");
}

// A render that fails (here: unstable) into a folder that did not exist removes the folder,
// and the parents it created; an existing folder stays.
TEST(FaultsLeftovers, AFailedRenderIntoANewFolderRemovesIt) {
  const fs::path dir = freshDir("faults_new_folder");
  const std::string unstable =
      writeFile(dir / "u.toml", smallScene("u", "integrator = \"euler\"\ndt = 0.01",
                                           "[[particle]]\nposition = [0.5, 1.0, 0.0]\nmass = 0.01\n"
                                           "[[spring]]\na = 0\nb = 1\nks = 1e7\nrest = 0.1\n"));
  const fs::path out = dir / "new" / "deeper" / "out";
  CliResult r = runChild({"render", unstable, "-o", out.string(), "-q"}, dir / "log");
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_FALSE(fs::exists(dir / "new")) << "the failed render left the folders it created";
  fs::create_directories(dir / "kept");
  r = runChild({"render", unstable, "-o", (dir / "kept").string(), "-q"}, dir / "log");
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_TRUE(fs::is_directory(dir / "kept"));
}

// ---- 4. memory ---------------------------------------------------------------------------

// 4 million particles with 1000 frames of trails need hundreds of GB: refused with exit 2 and
// the estimate, under an address-space limit of 4 GiB (so on every machine), by check, render
// and simulate --cache (which records the trails), before anything is written.
TEST(FaultsMemory, ARunBeyondTheAvailableMemoryIsRefusedWithTheEstimate) {
  const fs::path dir = freshDir("faults_memory_refusal");
  const std::string scene =
      writeFile(dir / "trails.toml",
                "[scene]\nname = \"trails\"\nduration = 40\n[render]\ntrails = 1000\n"
                "[[particles]]\ncount = 4000000\n");
  const std::string out = (dir / "out").string();
  const std::vector<std::vector<std::string>> commands = {
      {"check", scene},
      {"render", scene, "-o", out, "-q"},
      {"simulate", scene, "--cache", (dir / "cache").string(), "-q"}};  // trails are cached
  for (const auto& args : commands) {
    const CliResult r = runChild(args, dir / "log", rlim_t{4} << 30);
    EXPECT_EQ(r.status, 2) << args[0] << ": " << r.out;
    EXPECT_CONTAINS(r.out, "trails.toml: the run needs about ");
    EXPECT_CONTAINS(r.out, "trails ");
    EXPECT_CONTAINS(r.out, "--force");
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
  EXPECT_FALSE(fs::exists(dir / "cache"));
}

// check prints the estimate of a scene that fits.
TEST(FaultsMemory, CheckPrintsTheEstimate) {
  const fs::path dir = freshDir("faults_memory_check");
  const std::string scene = writeFile(dir / "s.toml", smallScene("s"));
  const CliResult r = runChild({"check", scene}, dir / "log");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_CONTAINS(r.out, "memory     about ");
}

// --force runs it anyway; where an allocation then fails, the run ends with exit 1 and a
// message, and leaves no staging folder and no output folder (it created it).
TEST(FaultsMemory, AForcedRunThatRunsOutOfMemoryFailsCleanly) {
  const fs::path dir = freshDir("faults_memory_force");
  const std::string scene = writeFile(dir / "big.toml",
                                      "[scene]\nname = \"big\"\n[render]\nwidth = 64\nheight = 48\n"
                                      "[[particles]]\ncount = 20000000\n");
  const fs::path out = dir / "out";
  const CliResult r = runChild({"render", scene, "-o", out.string(), "--force", "-q"}, dir / "log",
                               rlim_t{2} << 30);
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_CONTAINS(r.out, "out of memory");
  EXPECT_FALSE(fs::exists(out));
  const CliResult s =
      runChild({"simulate", scene, "--trace", (dir / "t.csv").string(), "--force", "-q"},
               dir / "log2", rlim_t{2} << 30);
  EXPECT_EQ(s.status, 1) << s.out;
  EXPECT_FALSE(fs::exists(dir / "t.csv"));
}

// [compare] lanes are copies of the scene: 8 lanes of 3 million particles are 24 million,
// more than the limit of 20 million (before, each lane was checked alone).
TEST(FaultsMemory, CompareLanesCountAgainstTheParticleLimit) {
  const std::string lanes =
      "[compare]\nintegrators = [\"euler\", \"midpoint\", \"rk4\", \"verlet\", "
      "\"symplectic-euler\", \"implicit-euler\", \"euler\", \"rk4\"]\n";
  EXPECT_CONTAINS(errorOf(kHead + lanes + "[[particles]]\ncount = 3000000\n"), "8 [compare] lanes");
  EXPECT_NO_THROW(parseSceneText(kHead + lanes + "[[particles]]\ncount = 2000000\n", "ok.toml"));
}

// ---- 5. the smaller ones -----------------------------------------------------------------

TEST(FaultsCli, SeedsOutsideZeroTo2To64MinusOneAreRefused) {
  const fs::path dir = freshDir("faults_seed");
  const std::string scene = writeFile(dir / "s.toml", smallScene("s"));
  for (const char* seed :
       {"-1", "18446744073709551616", "99999999999999999999999", "1e3", "0x10"}) {
    const CliResult r = runChild({"check", scene, "--seed", seed}, dir / "log");
    EXPECT_EQ(r.status, 2) << seed << ": " << r.out;
    EXPECT_CONTAINS(r.out, "--seed");
  }
  EXPECT_EQ(runChild({"check", scene, "--seed", "18446744073709551615"}, dir / "log").status, 0);
  EXPECT_EQ(runChild({"check", scene, "--seed", "0"}, dir / "log").status, 0);
}

// 1000 s at 1000 fps is round(D·F) + 1 = 1 000 001 frames, one more than the documented
// maximum: refused in the scene and from the flags; 999.999 s is 1 000 000 frames, accepted.
TEST(FaultsCli, MoreThanAMillionFramesIsRefused) {
  EXPECT_CONTAINS(errorOf("[scene]\nname = \"t\"\nduration = 1000\nfps = 1000\n"),
                  "1000001 frames");
  EXPECT_NO_THROW(
      parseSceneText("[scene]\nname = \"t\"\nduration = 999.999\nfps = 1000\n", "ok.toml"));
  const fs::path dir = freshDir("faults_frames");
  const std::string scene = writeFile(dir / "s.toml", smallScene("s"));
  const CliResult r =
      runChild({"check", scene, "--duration", "1000", "--fps", "1000"}, dir / "log");
  EXPECT_EQ(r.status, 2) << r.out;
}

// eye = [1.797e308, 2, 6] is a finite double but no float: check said "valid" and render
// failed without a position. Both now refuse it at the key, with file:line:column; and a
// camera the renderer finds degenerate in float is refused by check too.
TEST(FaultsCli, CheckAndRenderAgreeOnTheCamera) {
  const fs::path dir = freshDir("faults_camera");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"eye = [1.797e308, 2.0, 6.0]",
       "c.toml:4:7: [camera] eye: expected coordinates within ±1e15 m, got 1.797e+308"},
      {"eye = [0.0, 1.0, 1e-7]\ntarget = [0.0, 1.0, 0.0]",  // 1e-7 m apart: none in float
       "c.toml:3:1: [camera]: degenerate camera: eye and target are the same point"},
  };
  for (const auto& [camera, message] : cases) {
    const std::string scene =
        writeFile(dir / "c.toml", "[scene]\nname = \"c\"\n[camera]\n" + camera +
                                      "\n[render]\nwidth = 64\n"
                                      "height = 48\n");
    const CliResult check = runChild({"check", scene}, dir / "log");
    const CliResult render =
        runChild({"render", scene, "-o", (dir / "out").string(), "-q"}, dir / "log");
    EXPECT_EQ(check.status, 2) << camera << "\n" << check.out;
    EXPECT_EQ(render.status, 2) << camera << "\n" << render.out;
    EXPECT_CONTAINS(check.out, message);
    EXPECT_CONTAINS(render.out, message);
  }
}

// A name of 500 000 characters with NUL bytes: the message shows at most 80 bytes of it,
// escaped, and says how long it was.
TEST(FaultsCli, LongAndNulNamesAreTruncatedAndEscapedInMessages) {
  const fs::path dir = freshDir("faults_names");
  std::string name;
  for (int i = 0; i < 100000; ++i) name += "ab\\u0000c";
  const std::string scene = writeFile(dir / "n.toml", "[scene]\nname = \"" + name + "\"\n");
  const CliResult r = runChild({"check", scene}, dir / "log");
  EXPECT_EQ(r.status, 2) << r.out.substr(0, 2000);
  EXPECT_LT(r.out.size(), 1000u);
  EXPECT_EQ(r.out.find('\0'), std::string::npos) << "a raw NUL reached the terminal";
  EXPECT_CONTAINS(r.out, "ab\\x00cab\\x00c");
  EXPECT_CONTAINS(r.out, "(400000 bytes)");
}

// The ~180 B per frame that render grows by is libavformat's MP4 index (a 64-byte entry per
// frame until the end: docs/notes-app.md): the estimate counts it, so at 999 001 frames the
// encoder part is at least 999 001 × 64 B, and it grows with the frame count.
TEST(FaultsCli, TheEstimateCountsTheMp4IndexOfEveryFrame) {
  const fs::path dir = freshDir("faults_mp4_index");
  const std::string scene = writeFile(dir / "s.toml", smallScene("s"));
  const auto encoderBytes = [&](const std::string& duration) {
    const CliResult r =
        runChild({"check", scene, "--duration", duration, "--fps", "1000"}, dir / "log");
    EXPECT_EQ(r.status, 0) << r.out;
    std::smatch m;
    EXPECT_TRUE(std::regex_search(r.out, m, std::regex(R"(encoder ([0-9.]+) (KB|MB|GB))")))
        << r.out;
    const double unit = m[2] == "KB" ? 1e3 : m[2] == "MB" ? 1e6 : 1e9;
    return std::stod(m[1]) * unit;
  };
  const double many = encoderBytes("999"), few = encoderBytes("1");
  EXPECT_GE(many - few, 999000 * 64.0);
}

// The blow-up guard's message for the world a scene text builds ("" when it is stable).
std::string instabilityOf(const std::string& text) {
  try {
    worldOf(text)->checkStable();
  } catch (const UnstableError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no instability in:\n" << text;
  return {};
}

// A finite but huge velocity (1e200 m/s: its square overflows) is reported with its speed,
// not as "(not finite)".
TEST(FaultsSim, InstabilityMessageGivesTheSpeedOfAFiniteRunaway) {
  const std::string m = instabilityOf(kHead + "[[particle]]\nvelocity = [1e200, 0.0, 0.0]\n");
  EXPECT_EQ(m.find("not finite"), std::string::npos) << m;
  EXPECT_CONTAINS(m, "speed 1e+200 m/s > max_speed");
}

// Unstable before any step (the scene's own initial state): the message says so, instead of
// "by step 0 … with a step of 0 s".
TEST(FaultsSim, InstabilityOfTheInitialStateSaysSo) {
  const std::string m = instabilityOf(kHead + "[[particle]]\nvelocity = [2e4, 0.0, 0.0]\n");
  EXPECT_EQ(m.find("step 0"), std::string::npos) << m;
  EXPECT_EQ(m.find("a step of 0 s"), std::string::npos) << m;
  EXPECT_CONTAINS(m, "initial state");
}

}  // namespace
