# Benchmarks: measured, never pass/fail. scripts/bench.sh runs them all and writes the
# results table; see README "Benchmarks".
add_executable(bench_effects bench_effects.cpp)
target_link_libraries(bench_effects PRIVATE partsim_lib benchmark::benchmark)

# Rendering, PNG and pipeline rows (scripts/bench-render.sh runs them).
add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE partsim_lib benchmark::benchmark)
add_executable(bench_png bench_png.cpp stb_defaults.cpp png_handwritten.cpp)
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
target_link_libraries(bench_png PRIVATE PkgConfig::STB PkgConfig::LIBDEFLATE)
# One output stage alone (PNG or video) on frames already rendered: the pipeline row's sum.
add_executable(bench_stages bench_stages.cpp)
target_link_libraries(bench_stages PRIVATE partsim_lib)

# The hand-written floor of the 1M-particle `partsim simulate` row.
add_executable(floor_simulate floor_simulate.cpp)
target_link_libraries(floor_simulate PRIVATE partsim_scene)

# Cost growth: ns per particle-step against particle count, cloth step time and CG
# iterations against grid size.
add_executable(bench_scaling bench_scaling.cpp)
target_link_libraries(bench_scaling PRIVATE partsim_lib)
# The implicit step's solve: Eigen's ConjugateGradient against partsim's hand-written CG.
add_executable(bench_eigen_cg bench_eigen_cg.cpp)
target_link_libraries(bench_eigen_cg PRIVATE partsim_lib)

# Comparisons with other libraries, built only when their Debian packages are there
# (scripts/install-deps.sh --bench installs them).
find_package(Boost 1.74 QUIET)
if(Boost_FOUND AND EXISTS "${Boost_INCLUDE_DIRS}/boost/numeric/odeint.hpp")
  add_executable(bench_odeint bench_odeint.cpp)
  target_link_libraries(bench_odeint PRIVATE partsim_lib Boost::headers)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-mavx2 PARTSIM_HAVE_MAVX2)
  if(PARTSIM_HAVE_MAVX2)  # Odeint built for an AVX2 CPU (run only where the CPU has it: bench.sh)
    add_executable(bench_odeint_avx2 bench_odeint.cpp)
    target_compile_options(bench_odeint_avx2 PRIVATE -mavx2)
    target_compile_definitions(bench_odeint_avx2 PRIVATE PARTSIM_ODEINT_AVX2)
    target_link_libraries(bench_odeint_avx2 PRIVATE partsim_lib Boost::headers)
  endif()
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
  # Particle contacts against Bullet's rigid spheres, and their cost from 10k to 1M balls.
  add_executable(bench_contacts bench_contacts.cpp)
  target_include_directories(bench_contacts SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
  target_compile_options(bench_contacts PRIVATE -Wno-shadow)
  target_link_libraries(bench_contacts PRIVATE partsim_lib ${BULLET_LINK_LIBRARIES})
else()
  message(STATUS "bench_cloth_bullet, bench_contacts not built: Bullet not found "
                 "(install libbullet-dev: scripts/install-deps.sh --bench)")
endif()

# The text overlay on one frame (its layout is the executable's, src/app/overlay.cpp).
add_executable(bench_overlay bench_overlay.cpp ${PROJECT_SOURCE_DIR}/src/app/overlay.cpp)
target_link_libraries(bench_overlay PRIVATE partsim_lib benchmark::benchmark)
