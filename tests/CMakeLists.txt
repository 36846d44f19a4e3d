# Tests (GoogleTest), discovered by CTest: one executable per tests/test_*.cpp,
# each testing one concept. Tests that drive the command-line tool get its path as
# PARTSIM_EXE; files they write go under PARTSIM_TEST_TMP (inside the build folder).
include(GoogleTest)
file(GLOB PARTSIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
# `cmake --build B --target partsim_unit_tests` builds only the unit tests;
# `--target partsim_sanitizer_tests` only those CI's sanitizer stage runs: the unit tests less
# the render tests and the study sweeps below.
add_custom_target(partsim_unit_tests)
add_custom_target(partsim_sanitizer_tests)
# Render tests (label "unit_render", which `-L unit` still selects): unit tests whose code under
# test is render/ drawing through OSMesa/EGL (llvmpipe, which is not instrumented), golden
# images of it, or the camera. CI's sanitizer stage neither builds nor runs them; render/ itself
# is instrumented there and runs in every CLI test that renders (cache, compare, faults, ...).
set(PARTSIM_RENDER_TESTS test_render test_render_passes test_egl test_camera_path test_look
    test_golden test_draw_model)
# The study sweeps (test_study, label "unit_study"): `partsim study` re-running every integrator
# over its problems and steps, through code the integrator and SceneStudy tests run too; CI's
# sanitizer stage neither builds nor runs them (.ci/run says why).
set(PARTSIM_STUDY_TESTS test_study)
# Release: the test executables' own sources (the test file, and the few src/ files a test
# compiles in itself) are compiled at -O0; the libraries they call keep -O3. A test file is
# mostly gtest's expanded macros: at -O0 it compiles in about half the CPU time and the tests
# run as fast (measured in docs/notes-app.md "CI time"). Not -O1: there GCC
# 12's -Warray-bounds gives false positives on a std::string concatenation, depending on
# inlining and the length of PARTSIM_SOURCE_DIR. The sanitizer stage compiles the unit tests it
# runs at -Og, where the flow-based warnings run too.
# PARTSIM_TEST_PCH (the presets turn it on): tests/test_pch.h precompiled once, for all tests.
option(PARTSIM_TEST_PCH "Precompile the test files' common headers (tests/test_pch.h)" OFF)
# The test executables link with lld where the compiler can use it (scripts/install-deps.sh
# installs it): a sanitizer-built test links in 0.5 CPU s instead of 1.4 with GNU ld
# (docs/notes-app.md "CI time"). partsim and the benchmarks keep the default linker.
# PARTSIM_TEST_PER_FILE (on in the asan preset): one CTest test per test executable, running all
# its gtest tests in one process, instead of one CTest test (one process) per gtest test. A
# process under the sanitizers costs about 0.24 CPU s before and after its tests (the runtime,
# static initialisation, LeakSanitizer's exit check), which one process per file pays once. A
# failing gtest test fails its file's CTest test; gtest's output, printed on failure, names it
# with "[  FAILED  ]" (.ci/run lists those lines at the end). Tests to leave out go in the
# GTEST_FILTER environment variable (the asan test preset sets it), as gtest patterns.
option(PARTSIM_TEST_PER_FILE "One CTest test per test executable instead of one per gtest test" OFF)
include(CheckLinkerFlag)
check_linker_flag(CXX -fuse-ld=lld PARTSIM_TEST_LLD)
set(PARTSIM_PCH_FROM "")
foreach(src IN LISTS PARTSIM_TEST_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE partsim_lib GTest::gtest_main PkgConfig::LIBAV PkgConfig::STB)
  target_compile_definitions(${name} PRIVATE
    PARTSIM_EXE="$<TARGET_FILE:partsim>"
    PARTSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    PARTSIM_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  add_dependencies(${name} partsim)
  if(PARTSIM_TEST_LLD)
    target_link_options(${name} PRIVATE -fuse-ld=lld)
  endif()
  # --as-needed: a shared library is recorded only where the test uses it. Every test links the
  # FFmpeg libraries (PkgConfig::LIBAV), which bring about 160 more at load time. Debian's GCC
  # passes --as-needed itself, but not with -fsanitize (its specs: %{!fsanitize=*:--as-needed}),
  # so under the sanitizers a test that never touches video loaded them all (docs/notes-app.md
  # "CI time").
  target_link_options(${name} PRIVATE LINKER:--as-needed)
  target_compile_options(${name} PRIVATE $<$<CONFIG:Release>:-O0>)
  if(PARTSIM_TEST_PCH AND PARTSIM_PCH_FROM)
    target_precompile_headers(${name} REUSE_FROM ${PARTSIM_PCH_FROM})
  elseif(PARTSIM_TEST_PCH)
    target_precompile_headers(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/test_pch.h)
    set(PARTSIM_PCH_FROM ${name})
  endif()
  if(name STREQUAL "test_fuzz_corpus")  # the fuzz target's own function (tests/fuzz/)
    target_sources(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_scene.cpp)
    target_include_directories(${name} SYSTEM PRIVATE ${PARTSIM_TOML_INCLUDE})
  endif()
  if(name STREQUAL "test_overlay")  # the overlay's layout is the executable's (src/app/)
    target_sources(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src/app/overlay.cpp)
  endif()
  # Tests that drive the whole binary (render, gallery, folder diffs, shards) are end-to-end ("e2e");
  # tests named test_stability_* are the stability suite (hard cases: stiff springs, large
  # steps, fast particles, resting contact; label "stability"); the rest are unit tests,
  # which CI also runs under ASan + UBSan.
  if(name MATCHES "^test_(cli|cli_errors|gallery|diff_dirs|diff_ci|shards|faults)$")
    set(label e2e)
  elseif(name MATCHES "^test_stability")
    set(label stability)
  elseif(name IN_LIST PARTSIM_RENDER_TESTS)
    set(label unit_render)
    add_dependencies(partsim_unit_tests ${name})
  elseif(name IN_LIST PARTSIM_STUDY_TESTS)
    set(label unit_study)
    add_dependencies(partsim_unit_tests ${name})
  else()
    set(label unit)
    add_dependencies(partsim_unit_tests ${name})
    add_dependencies(partsim_sanitizer_tests ${name})
  endif()
  if(PARTSIM_TEST_PER_FILE)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES LABELS ${label})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label})
  endif()
endforeach()

# The layering check (cmake/CheckLayers.cmake, also part of the default build) on the tree,
# and on a copy with planted forbidden includes, where it must fail and name each one.
add_test(NAME Layers.Check
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
                 -P ${PROJECT_SOURCE_DIR}/cmake/CheckLayers.cmake)
add_test(NAME Layers.PlantedIncludeFails
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/tmp/layers_planted
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/planted_include.cmake)
set_tests_properties(Layers.Check Layers.PlantedIncludeFails PROPERTIES LABELS build)

# `cmake --install` into a fresh prefix, the installed binary run from outside the tree, and
# programs built against the prefix with find_package(partsim) and with pkg-config
# (tests/install/run.sh). Not under the sanitizers: the consumers are plain builds, and the
# instrumented static libraries would need the sanitizer runtimes linked in.
if(NOT PARTSIM_SANITIZE)
  add_test(NAME Install.Package
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/run.sh ${PROJECT_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR} ${PROJECT_VERSION} ${CMAKE_INSTALL_LIBDIR}
                   ${CMAKE_CXX_COMPILER})
  # COST: CTest at -j starts the tests in descending cost, and without cost data (a fresh clone)
  # in the order they are defined, which put this one (about 9 s, the suite's longest) last,
  # alone on one core at the end of the run. A cost makes it start first.
  set_tests_properties(Install.Package PROPERTIES LABELS install TIMEOUT 300 COST 10)
endif()

# test_shard.cpp tests the app's --shard parsing (src/app/shard.cpp, part of the partsim
# executable, not of partsim_lib): compiled into the test.
target_sources(test_shard PRIVATE ${PROJECT_SOURCE_DIR}/src/app/shard.cpp)

# test_video_delivery.cpp checks that the memory estimate (src/app/memory_estimate.cpp, part of
# the executable) counts the GIF's kept frames: compiled into the test.
target_sources(test_video_delivery PRIVATE ${PROJECT_SOURCE_DIR}/src/app/memory_estimate.cpp)
# test_diff_ci.cpp tests the JSON and XML escaping of `diff` (src/app/diff_report.cpp).
target_sources(test_diff_ci PRIVATE ${PROJECT_SOURCE_DIR}/src/app/diff_report.cpp)
# test_check_warnings.cpp tests `check`'s warnings (src/app/check_warnings.cpp).
target_sources(test_check_warnings PRIVATE ${PROJECT_SOURCE_DIR}/src/app/check_warnings.cpp
                                           ${PROJECT_SOURCE_DIR}/src/app/memory_estimate.cpp)
# test_study_plot.cpp draws work-precision plots and checks their pixels
# (src/app/study_plot.cpp, src/app/timing_stats.cpp).
target_sources(test_study_plot PRIVATE ${PROJECT_SOURCE_DIR}/src/app/study_plot.cpp
                                       ${PROJECT_SOURCE_DIR}/src/app/timing_stats.cpp)
