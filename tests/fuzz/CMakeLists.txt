# tests/fuzz — the scene fuzzer: a libFuzzer target over the scene parser and the world
# builder (fuzz_scene.h), built with clang under AddressSanitizer and UndefinedBehaviorSanitizer.
# A project of its own, so the main build (GCC, no libFuzzer) is untouched:
#   cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz
# tests/fuzz/run.sh builds it and runs it (CI: .ci/run); README.md in this folder says more.
cmake_minimum_required(VERSION 3.22)
project(partsim_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
get_filename_component(PARTSIM_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

# Only where the compiler has libFuzzer (clang with its runtime: Debian's libclang-rt-14-dev).
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer")
check_cxx_source_compiles(
  "#include <cstdint>\n#include <cstddef>\nextern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }"
  PARTSIM_HAS_LIBFUZZER)
unset(CMAKE_REQUIRED_FLAGS)
if(NOT PARTSIM_HAS_LIBFUZZER)
  message(FATAL_ERROR "partsim fuzz: ${CMAKE_CXX_COMPILER} cannot build a libFuzzer target "
                      "(-fsanitize=fuzzer); use clang++ (and apt-get install libclang-rt-14-dev)")
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tomlplusplus 3 REQUIRED)  # its headers: scene/toml_impl.cpp compiles the parser
get_target_property(PARTSIM_TOML_INCLUDE tomlplusplus::tomlplusplus INTERFACE_INCLUDE_DIRECTORIES)

# What parseSceneText and buildLanes need: the scene, sim and solvers layers.
file(GLOB_RECURSE PARTSIM_FUZZ_SOURCES CONFIGURE_DEPENDS ${PARTSIM_ROOT}/src/scene/*.cpp
     ${PARTSIM_ROOT}/src/sim/*.cpp ${PARTSIM_ROOT}/src/solvers/*.cpp)
add_executable(fuzz_scene fuzz_main.cpp fuzz_scene.cpp ${PARTSIM_FUZZ_SOURCES})
target_include_directories(fuzz_scene PRIVATE ${PARTSIM_ROOT}/src)
target_include_directories(fuzz_scene SYSTEM PRIVATE ${PARTSIM_TOML_INCLUDE})
# PARTSIM_FUZZING: a failed toml++ internal check aborts (a finding) instead of throwing.
target_compile_definitions(fuzz_scene PRIVATE PARTSIM_FUZZING)
set(PARTSIM_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -gline-tables-only -O1 -ffp-contract=off)
target_compile_options(fuzz_scene PRIVATE ${PARTSIM_FUZZ_FLAGS})
target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_scene PRIVATE Eigen3::Eigen Threads::Threads)
# Compiled as combined sources, as the main build's presets do (cmake/UnityBuild.cmake).
include(${PARTSIM_ROOT}/cmake/UnityBuild.cmake)
partsim_unity_build(${PARTSIM_ROOT} fuzz_scene)
