// test_cli_errors.cpp — one form for every command-line error: each bad invocation, whether
// CLI11 rejects it (unknown flag, missing argument, not a number) or partsim does (a bad
// --size, a seed out of range, a missing file), exits 2 with stderr starting
// "partsim: error: "; every --help lists the exit statuses; --seed accepts exactly
// 0 .. 2^64 - 1 as digits.
#include <gtest/gtest.h>

#include "test_helpers.h"

using namespace testutil;
namespace fs = std::filesystem;

namespace {

const char* const kScene =
    "[scene]\nname = \"clierr\"\nduration = 0.1\nfps = 10\n"
    "[[particle]]\nposition = [0.0, 1.0, 0.0]\n";

// stderr only (stdout dropped), and the exit status; `dir` holds the captured stderr (each
// test its own: ctest runs them in parallel).
CliResult runStderr(const fs::path& dir, const std::string& args) {
  const std::string err = (dir / "stderr.txt").string();
  return run(args + " 2>" + err + " >/dev/null; s=$?; cat " + err + "; exit $s");
}

}  // namespace

TEST(CliErrorForm, EveryUsageAndInputErrorStartsWithPartsimErrorAndExitsTwo) {
  const fs::path dir = freshDir("clierr_form");
  const std::string ok = writeFile(dir / "ok.toml", kScene);
  const std::vector<std::string> bad = {
      "",                                                 // no subcommand
      "frobnicate " + ok,                                 // unknown subcommand
      "check",                                            // missing scene
      "check " + ok + " --bogus",                         // unknown flag
      "render " + ok + " --fps abc -q",                   // not a number
      "render " + ok + " --threads 0 -q",                 // out of range
      "diff " + ok,                                       // missing second argument
      "diff a.png b.png --threshold 300",                 // out of range
      "check " + (dir / "missing.toml").string(),         // missing file
      "render " + ok + " --size big -q",                  // partsim's own check
      "check " + ok + " --seed -3",                       // negative seed
      "check " + ok + " --seed=-3",                       //   in the = form
      "check " + ok + " --seed 18446744073709551616",     // 2^64
      "check " + ok + " --seed 99999999999999999999999",  // far above
      "check " + ok + " --seed 1e3",                      // not digits
      "check " + ok + " --seed 0x10",
      "check " + ok + " --seed ' 5'",
      "check " + ok + " --seed ''",
  };
  for (const std::string& args : bad) {
    const CliResult r = runStderr(dir, args);
    EXPECT_EQ(r.status, 2) << "partsim " << args << "\n" << r.out;
    EXPECT_EQ(r.out.rfind("partsim: error: ", 0), 0u) << "partsim " << args << "\n" << r.out;
    EXPECT_EQ(r.out.find("Run with --help"), std::string::npos) << r.out;  // CLI11's own form
  }
  // The seed's message says what is allowed.
  EXPECT_NE(runStderr(dir, "check " + ok + " --seed -3").out.find("0 to 18446744073709551615"),
            std::string::npos);
}

TEST(CliErrorForm, SeedsFromZeroToTwoToThe64MinusOneAreAccepted) {
  const fs::path dir = freshDir("clierr_seed");
  const std::string ok = writeFile(dir / "ok.toml", kScene);
  for (const char* seed : {"0", "1", "18446744073709551615"}) {
    const CliResult r = run("check " + ok + " --seed " + seed);
    EXPECT_EQ(r.status, 0) << seed << "\n" << r.out;
  }
}

TEST(CliErrorForm, EveryHelpListsTheExitStatuses) {
  for (const std::string cmd : {"", "render ", "simulate ", "check ", "diff ", "gallery ", "study ",
                                "compare ", "assemble "}) {
    const CliResult r = run(cmd + "--help");
    EXPECT_EQ(r.status, 0) << cmd;
    const std::size_t at = r.out.find("Exit status:");
    ASSERT_NE(at, std::string::npos) << cmd << "\n" << r.out;
    const std::string tail = r.out.substr(at);
    for (const char* line : {"\n  0 ", "\n  1 ", "\n  2 ", "\n  3 ", "\n  128+N "})
      EXPECT_NE(tail.find(line), std::string::npos) << cmd << " lacks" << line;
  }
}
