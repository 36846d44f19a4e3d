// fuzz_main.cpp — the libFuzzer entry point of the scene fuzzer (tests/fuzz/README.md).
#include <cstddef>
#include <cstdint>

#include "fuzz_scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  partsim::fuzz::fuzzScene(data, size);
  return 0;
}
