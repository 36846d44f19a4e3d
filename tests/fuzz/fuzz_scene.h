// fuzz_scene.h — one input of the scene fuzzer (tests/fuzz/): the bytes as a scene file,
// through the guard, toml++ and partsim's validation, and, when the scene is small, built into
// its worlds (buildLanes), checked, drawn into a Frame and stepped once. The libFuzzer target
// (fuzz_main.cpp) and the corpus test of the normal build (tests/test_fuzz_corpus.cpp) run it.
#pragma once

#include <cstddef>
#include <cstdint>

namespace partsim::fuzz {

// Returns normally for every expected outcome: a valid scene, a scene error (InputError), an
// unstable world (UnstableError). Anything else is a finding, and escapes: another exception,
// the guard stopping where toml++ then parses on (it must stop there too), a crash or a
// sanitizer report.
void fuzzScene(const std::uint8_t* data, std::size_t size);

}  // namespace partsim::fuzz
