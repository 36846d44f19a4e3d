# Benchmarks (Google Benchmark): measured, never pass/fail. See README "Benchmarks".
add_executable(bench_effects bench_effects.cpp)
target_link_libraries(bench_effects PRIVATE partsim_lib benchmark::benchmark)
