// test_fuzz_corpus.cpp — the scene fuzzer's inputs in the normal build (tests/fuzz/): every
// seed (tests/fuzz/corpus/, scenes/) and every regression input (tests/fuzz/regressions/: the
// inputs that crashed or misled partsim, issue 17) goes through the fuzzer's own function,
// which returns for every expected outcome; each regression input is also a scene error
// (exit 2). And the fuzzer's dictionary names every table, key and type of
// docs/scene-format.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <regex>
#include <set>
#include <sstream>

#include "fuzz/fuzz_scene.h"
#include "test_helpers.h"

using namespace partsim;
namespace fs = std::filesystem;

namespace {

std::vector<fs::path> filesIn(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename().string()[0] != '.') files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

const fs::path kFuzzDir = fs::path(PARTSIM_SOURCE_DIR) / "tests" / "fuzz";

void fuzzFile(const fs::path& file) {
  const std::string bytes = testutil::readFile(file);
  partsim::fuzz::fuzzScene(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
}

}  // namespace

TEST(FuzzCorpus, EverySeedRunsThroughTheFuzzTarget) {
  std::vector<fs::path> seeds = filesIn(kFuzzDir / "corpus");
  for (const auto& f : filesIn(fs::path(PARTSIM_SOURCE_DIR) / "scenes")) seeds.push_back(f);
  ASSERT_GE(seeds.size(), 10u);
  for (const auto& f : seeds) EXPECT_NO_THROW(fuzzFile(f)) << f;
}

// Each regression input runs through the fuzz target (no crash: before issue 17 some of them
// overflowed the stack or reached toml++'s unreachable code) and is refused as a scene error.
TEST(FuzzCorpus, EveryRegressionInputIsAFailedSceneNotACrash) {
  const std::vector<fs::path> inputs = filesIn(kFuzzDir / "regressions");
  ASSERT_GE(inputs.size(), 5u);
  for (const auto& f : inputs) {
    EXPECT_NO_THROW(fuzzFile(f)) << f;
    EXPECT_THROW(parseSceneText(testutil::readFile(f), f.string()), InputError) << f;
  }
}

// Every `[table]`, `key` and `"type"` named in a table row of docs/scene-format.md is an entry
// of tests/fuzz/scene.dict, so the fuzzer can spell the whole format.
TEST(FuzzCorpus, TheDictionaryNamesEveryDocumentedKey) {
  const std::string doc =
      testutil::readFile(fs::path(PARTSIM_SOURCE_DIR) / "docs" / "scene-format.md");
  const std::string dict = testutil::readFile(kFuzzDir / "scene.dict");
  std::set<std::string> words;
  const std::regex heading(R"(^## `(\[\[?[a-z]+\]?\])`)"), row(R"(^\| `([a-z_]+|"[a-z0-9-]+")`)"),
      second(R"(^\| `[a-z_]+`, `([a-z_]+)`)");
  std::istringstream in(doc);
  std::string line;
  std::smatch m;
  while (std::getline(in, line)) {
    for (const auto* re : {&heading, &row, &second})
      if (std::regex_search(line, m, *re)) words.insert(m[1]);
  }
  ASSERT_GE(words.size(), 60u);
  for (const auto& w : words) {
    std::string entry;  // the dictionary's quoted form: "name", "[scene]", "\"gravity\""
    for (char c : w) entry += c == '"' ? std::string("\\\"") : std::string(1, c);
    EXPECT_NE(dict.find("\"" + entry + "\""), std::string::npos) << w << " is not in scene.dict";
  }
}
