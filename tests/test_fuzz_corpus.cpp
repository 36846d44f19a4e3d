// test_fuzz_corpus.cpp — the scene fuzzer's inputs in the normal build (tests/fuzz/): every
// seed (tests/fuzz/corpus/, scenes/) and every regression input (tests/fuzz/regressions/: the
// inputs that crashed or misled partsim, issue 17) goes through the fuzzer's own function,
// which returns for every expected outcome; each regression input is also a scene error
// (exit 2). And the fuzzer's dictionary names every table, key and type of
// docs/scene-format.md.
#include <gtest/gtest.h>

#include <algorithm>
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
  // The first-column names of the table rows ("| `key` |", "| `a`, `b` |", "| `\"type\"` |")
  // and the headings ("## `[table]`").
  const auto backticked = [](const std::string& line, std::size_t at) {
    const std::size_t end = line.find('`', at + 1);
    return end == std::string::npos ? std::string() : line.substr(at + 1, end - at - 1);
  };
  const auto plainName = [](const std::string& w) {
    return !w.empty() && std::all_of(w.begin(), w.end(), [](char c) {
      return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '"';
    });
  };
  std::set<std::string> words;
  std::istringstream in(doc);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("## `[", 0) == 0) words.insert(backticked(line, 3));
    if (line.rfind("| `", 0) != 0) continue;
    const std::string first = backticked(line, 2);
    if (!plainName(first)) continue;
    words.insert(first);
    const std::size_t after = 2 + first.size() + 2;  // past "`first`"
    if (line.compare(after, 3, ", `") == 0) words.insert(backticked(line, after + 2));
  }
  ASSERT_GE(words.size(), 60u);
  for (const auto& w : words) {
    std::string entry;  // the dictionary's quoted form: "name", "[scene]", "\"gravity\""
    for (char c : w) entry += c == '"' ? std::string("\\\"") : std::string(1, c);
    EXPECT_NE(dict.find("\"" + entry + "\""), std::string::npos) << w << " is not in scene.dict";
  }
}
