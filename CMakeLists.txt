cmake_minimum_required(VERSION 3.22)
project(partsim VERSION 0.1.0 LANGUAGES C CXX)

# partsim: a scene file -> simulation -> OSMesa -> PNG frames -> MP4, with no display.
# Libraries (one per layer, dependencies pointing one way, see DESIGN.md):
#   partsim_core   Frame, Image, errors            (header-only)
#   partsim_sim    particles, forces, colliders, emitters, integrators   -> core, Eigen
#   partsim_scene  TOML -> SceneSpec -> World                             -> sim, toml++
#   partsim_render GL context (OSMesa or EGL, dlopened), shaders, passes   -> core, GLM
#   partsim_io     PNG, MP4, trace CSV, image diff                        -> core, stb, libav*
#   partsim_lib    all of the above, what the CLI and the tests link

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PARTSIM_WERROR "Treat compiler warnings as errors" OFF)
option(PARTSIM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PARTSIM_TESTS "Build the test suite" ON)
option(PARTSIM_BENCH "Build the benchmarks (Google Benchmark)" ON)

include(cmake/Dependencies.cmake)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(PARTSIM_WERROR)
  add_compile_options(-Werror)
endif()
if(PARTSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---- core -------------------------------------------------------------------
add_library(partsim_core INTERFACE)
target_include_directories(partsim_core INTERFACE ${CMAKE_SOURCE_DIR}/src)

# ---- sim + solvers (Eigen only) --------------------------------------------------
file(GLOB_RECURSE PARTSIM_SIM_SOURCES CONFIGURE_DEPENDS src/sim/*.cpp src/solvers/*.cpp)
add_library(partsim_sim STATIC ${PARTSIM_SIM_SOURCES})
target_link_libraries(partsim_sim PUBLIC partsim_core Eigen3::Eigen Threads::Threads)
# Determinism across thread counts (core/parallel.h) needs every element computed by the same
# operations wherever a loop is cut: no fused multiply-add contraction, which GCC may apply in
# a vectorised loop body and not in its scalar remainder (only matters with -march/-mfma).
target_compile_options(partsim_sim PRIVATE -ffp-contract=off)

# ---- scene (TOML) ----------------------------------------------------------------
file(GLOB_RECURSE PARTSIM_SCENE_SOURCES CONFIGURE_DEPENDS src/scene/*.cpp)
add_library(partsim_scene STATIC ${PARTSIM_SCENE_SOURCES})
target_link_libraries(partsim_scene PUBLIC partsim_sim PRIVATE tomlplusplus::tomlplusplus)

# ---- render (GLM; OSMesa/EGL opened at run time; shaders embedded at build time) -----
file(GLOB PARTSIM_SHADERS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/shaders/*.glsl)
set(PARTSIM_SHADERS_CPP ${CMAKE_BINARY_DIR}/generated/shaders_embedded.cpp)
add_custom_command(
  OUTPUT ${PARTSIM_SHADERS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${PARTSIM_SHADERS_CPP} -DSHADER_DIR=${CMAKE_SOURCE_DIR}/shaders
          -P ${CMAKE_SOURCE_DIR}/cmake/EmbedShaders.cmake
  DEPENDS ${PARTSIM_SHADERS} ${CMAKE_SOURCE_DIR}/cmake/EmbedShaders.cmake
  COMMENT "Embedding GLSL shaders from shaders/")
file(GLOB_RECURSE PARTSIM_RENDER_SOURCES CONFIGURE_DEPENDS src/render/*.cpp)
add_library(partsim_render STATIC ${PARTSIM_RENDER_SOURCES} ${PARTSIM_SHADERS_CPP})
# No GL library is linked: the backends dlopen libOSMesa / libEGL (render/gl_api.h says why).
target_link_libraries(partsim_render PUBLIC partsim_core PRIVATE partsim_gl_headers glm::glm
                      ${CMAKE_DL_LIBS})

# ---- io (stb_image, libdeflate, FFmpeg libraries) ---------------------------------
file(GLOB_RECURSE PARTSIM_IO_SOURCES CONFIGURE_DEPENDS src/io/*.cpp)
add_library(partsim_io STATIC ${PARTSIM_IO_SOURCES})
target_link_libraries(partsim_io PUBLIC partsim_core Threads::Threads
                      PRIVATE PkgConfig::STB PkgConfig::LIBAV PkgConfig::LIBDEFLATE ZLIB::ZLIB)

# ---- the library everything links ---------------------------------------------------
add_library(partsim_lib INTERFACE)
target_link_libraries(partsim_lib INTERFACE partsim_scene partsim_sim partsim_render partsim_io)

# ---- the command-line tool -----------------------------------------------------------
file(GLOB PARTSIM_APP_SOURCES CONFIGURE_DEPENDS src/app/*.cpp)
add_executable(partsim ${PARTSIM_APP_SOURCES})
target_link_libraries(partsim PRIVATE partsim_lib CLI11::CLI11)
target_compile_definitions(partsim PRIVATE PARTSIM_VERSION="${PROJECT_VERSION}")

# ---- tests ----------------------------------------------------------------------------
if(PARTSIM_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PARTSIM_BENCH)
  add_subdirectory(bench)
endif()
