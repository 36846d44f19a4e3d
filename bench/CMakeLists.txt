# Benchmarks: measured, never pass/fail. scripts/bench.sh runs them all and writes the
# results table; see README "Benchmarks".
add_executable(bench_effects bench_effects.cpp)
target_link_libraries(bench_effects PRIVATE partsim_lib benchmark::benchmark)

# The hand-written floor of the 1M-particle `partsim simulate` row.
add_executable(floor_simulate floor_simulate.cpp)
target_link_libraries(floor_simulate PRIVATE partsim_scene)

# Cost growth: ns per particle-step against particle count, cloth step time and CG
# iterations against grid size.
add_executable(bench_scaling bench_scaling.cpp)
target_link_libraries(bench_scaling PRIVATE partsim_lib)

# Comparisons with other libraries, built only when their Debian packages are there
# (scripts/install-deps.sh --bench installs them).
find_package(Boost 1.74 QUIET)
if(Boost_FOUND AND EXISTS "${Boost_INCLUDE_DIRS}/boost/numeric/odeint.hpp")
  add_executable(bench_odeint bench_odeint.cpp)
  target_link_libraries(bench_odeint PRIVATE partsim_lib Boost::headers)
else()
  message(STATUS "bench_odeint not built: Boost.Odeint headers not found "
                 "(install libboost-dev: scripts/install-deps.sh --bench)")
endif()
pkg_check_modules(BULLET QUIET IMPORTED_TARGET bullet)
if(BULLET_FOUND)
  add_executable(bench_cloth_bullet bench_cloth_bullet.cpp)
  # Bullet's headers are not ours: no warnings-as-errors for them.
  target_include_directories(bench_cloth_bullet SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
  target_compile_options(bench_cloth_bullet PRIVATE -Wno-shadow)  # Bullet has a global `seed`
  target_link_libraries(bench_cloth_bullet PRIVATE partsim_lib ${BULLET_LINK_LIBRARIES})
else()
  message(STATUS "bench_cloth_bullet not built: Bullet not found "
                 "(install libbullet-dev: scripts/install-deps.sh --bench)")
endif()
