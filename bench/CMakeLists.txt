# Benchmarks (Google Benchmark): measured, never pass/fail. See README "Benchmarks".
add_executable(bench_effects bench_effects.cpp)
target_link_libraries(bench_effects PRIVATE partsim_lib benchmark::benchmark)

# Rendering, PNG and pipeline rows (scripts/bench-render.sh runs them).
add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE partsim_lib benchmark::benchmark)
add_executable(bench_png bench_png.cpp stb_defaults.cpp)
target_link_libraries(bench_png PRIVATE partsim_lib benchmark::benchmark)
# The minimal OSMesa program the renderer is compared with: no partsim code at all. It links
# libOSMesa directly (partsim itself opens it at run time), so it needs libosmesa6-dev
# (scripts/install-deps.sh --bench).
pkg_check_modules(OSMESA QUIET IMPORTED_TARGET osmesa)
if(OSMESA_FOUND)
  add_executable(osmesa_floor osmesa_floor.cpp)
  target_link_libraries(osmesa_floor PRIVATE PkgConfig::OSMESA glm::glm)
  target_compile_definitions(osmesa_floor PRIVATE GL_GLEXT_PROTOTYPES
                             PARTSIM_SHADER_DIR="${CMAKE_SOURCE_DIR}/shaders")
else()
  message(STATUS "bench: osmesa_floor not built (needs libosmesa6-dev: scripts/install-deps.sh --bench)")
endif()
target_compile_definitions(bench_png PRIVATE PARTSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(bench_png PRIVATE PkgConfig::STB)
# One output stage alone (PNG or video) on frames already rendered: the pipeline row's sum.
add_executable(bench_stages bench_stages.cpp)
target_link_libraries(bench_stages PRIVATE partsim_lib)
