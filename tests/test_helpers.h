// test_helpers.h — shared by the tests: scratch folders under the build tree, small file
// helpers, and running the partsim binary (exit status and output).
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <string>

#include "core/error.h"
#include "scene/scene_spec.h"
#include "scene/world_builder.h"

namespace testutil {

struct CliResult {
  int status = -1;
  std::string out;  // stdout and stderr together
};

// Runs `partsim ARGS`, with `env` (e.g. "LP_NUM_THREADS=1") set for it when given, in the
// folder `cwd` when given.
inline CliResult run(const std::string& args, const std::string& env = "",
                     const std::string& cwd = "") {
  CliResult r;
  const std::string cmd = (cwd.empty() ? std::string() : "cd \'" + cwd + "\' && ") + env +
                          (env.empty() ? "" : " ") + std::string(PARTSIM_EXE) + " " + args +
                          " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  return r;
}

inline CliResult runIn(const std::filesystem::path& cwd, const std::string& args) {
  return run(args, "", cwd.string());
}

// A fresh, empty folder under the build tree for one test.
inline std::filesystem::path freshDir(const std::string& name) {
  const auto d = std::filesystem::path(PARTSIM_TEST_TMP) / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

inline std::string writeFile(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p.string();
}

// A shipped scene by name: scenePath("fountain") = <source>/scenes/fountain.toml.
inline std::string scenePath(const std::string& name) {
  return (std::filesystem::path(PARTSIM_SOURCE_DIR) / "scenes" / (name + ".toml")).string();
}

// The name `render` gives frame k: frame_00042.png.
inline std::string frameName(int k) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%05d.png", k);
  return name;
}

inline std::string readFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The part of docs/scene-format.md from the line `heading` to the next "## " heading.
inline std::string docSection(const std::string& heading) {
  std::istringstream in(readFile(std::string(PARTSIM_SOURCE_DIR) + "/docs/scene-format.md"));
  std::string line, section;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) {
      if (inside) break;
      inside = line.rfind(heading, 0) == 0;
    }
    if (inside) section += line + "\n";
  }
  return section;
}

inline std::set<std::string> listDir(const std::filesystem::path& dir) {
  std::set<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    names.insert(e.path().filename().string());
  return names;
}

// Scene files in tests: the smallest valid head, the error a text gives (an InputError,
// exit 2), and the world a text builds.
inline const std::string kHead = "[scene]\nname = \"t\"\n";

inline std::string errorOf(const std::string& text) {
  try {
    partsim::parseSceneText(text, "bad.toml");
  } catch (const partsim::InputError& e) {
    EXPECT_EQ(e.exitCode(), 2);
    return e.what();
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return {};
}

inline std::unique_ptr<partsim::World> worldOf(const std::string& text) {
  return partsim::buildWorld(partsim::parseSceneText(text, "test.toml"));
}

}  // namespace testutil

#define EXPECT_CONTAINS(hay, needle) \
  EXPECT_NE((hay).find(needle), std::string::npos) << "message: " << (hay)
