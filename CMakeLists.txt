cmake_minimum_required(VERSION 3.22)
project(partsim VERSION 0.1.0 LANGUAGES C CXX)

# partsim: a scene file -> simulation -> OSMesa -> PNG frames -> MP4, with no display.
# Libraries (one per layer, dependencies pointing one way, see DESIGN.md; the include edges
# each layer may use are checked by cmake/CheckLayers.cmake, which holds the table):
#   partsim_core    Frame, Image, errors, core/version.h      (header-only) -> Threads
#   partsim_solvers integrators behind the solver interface    -> core, Eigen, Threads
#   partsim_sim     particles, forces, colliders, emitters      -> solvers
#   partsim_scene   TOML -> SceneSpec -> World                  -> sim, toml++ (headers, private)
#   partsim_render  GL context (OSMesa or EGL, dlopened), shaders, passes -> core, GLM
#   partsim_io      PNG, MP4, trace CSV, image diff             -> core, stb, libav* (private)
#   partsim_lib     all of the above, what the CLI, the tests and the benchmarks link
# `cmake --install` installs bin/partsim, the static libraries, their headers under
# include/partsim/ and the CMake package partsim (targets partsim::core, ... partsim::partsim)
# plus lib/pkgconfig/partsim.pc.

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
option(PARTSIM_UNITY_BUILD "Compile the libraries and the app as a few combined sources each" OFF)

include(cmake/Dependencies.cmake)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(PARTSIM_WERROR)
  add_compile_options(-Werror)
endif()
if(PARTSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# ---- the layering check -------------------------------------------------------------
# Re-run (before any library compiles) whenever a source under src/ changes; a forbidden
# include fails the build with file:line and the edge.
file(GLOB_RECURSE PARTSIM_ALL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*)
set(PARTSIM_LAYERS_STAMP ${PROJECT_BINARY_DIR}/check_layers.stamp)
add_custom_command(
  OUTPUT ${PARTSIM_LAYERS_STAMP}
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -DSTAMP=${PARTSIM_LAYERS_STAMP}
          -P ${PROJECT_SOURCE_DIR}/cmake/CheckLayers.cmake
  DEPENDS ${PARTSIM_ALL_SOURCES} ${PROJECT_SOURCE_DIR}/cmake/CheckLayers.cmake
  COMMENT "Checking the layering of src/ (cmake/CheckLayers.cmake)")
add_custom_target(partsim_check_layers ALL DEPENDS ${PARTSIM_LAYERS_STAMP})

# ---- the version: project(VERSION) above is the one place it is written ------------------
configure_file(cmake/version.h.in ${PROJECT_BINARY_DIR}/generated/core/version.h @ONLY)

# ---- core -------------------------------------------------------------------
add_library(partsim_core INTERFACE)
target_include_directories(partsim_core INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>  # core/version.h
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/partsim>)
target_compile_features(partsim_core INTERFACE cxx_std_20)
target_link_libraries(partsim_core INTERFACE Threads::Threads)  # core/thread_pool.h

# Determinism across thread counts (core/parallel.h) needs every element computed by the same
# operations wherever a loop is cut: no fused multiply-add contraction, which GCC may apply in
# a vectorised loop body and not in its scalar remainder (only matters with -march/-mfma).
set(PARTSIM_FP_FLAGS -ffp-contract=off)
# The simulation's hot loops are short and memory-bound (v += h a; x += h v over a block):
# their speed moved by 5-7 % with where the linker happened to place them relative to a 64-byte
# boundary (docs/bench-history.md, "Loop alignment"). Aligning every loop head to 64 bytes
# makes that placement fixed. Layout only: the same instructions, the same bits.
set(PARTSIM_LOOP_FLAGS -falign-loops=64)

# ---- solvers (Eigen only) ---------------------------------------------------------------
file(GLOB_RECURSE PARTSIM_SOLVERS_SOURCES CONFIGURE_DEPENDS src/solvers/*.cpp)
add_library(partsim_solvers STATIC ${PARTSIM_SOLVERS_SOURCES})
target_link_libraries(partsim_solvers PUBLIC partsim_core Eigen3::Eigen Threads::Threads)
target_compile_options(partsim_solvers PRIVATE ${PARTSIM_FP_FLAGS} ${PARTSIM_LOOP_FLAGS})

# ---- sim (every folder under src/sim/, e.g. forces/) ---------------------------------------
file(GLOB_RECURSE PARTSIM_SIM_SOURCES CONFIGURE_DEPENDS src/sim/*.cpp)
add_library(partsim_sim STATIC ${PARTSIM_SIM_SOURCES})
target_link_libraries(partsim_sim PUBLIC partsim_solvers)
target_compile_options(partsim_sim PRIVATE ${PARTSIM_FP_FLAGS} ${PARTSIM_LOOP_FLAGS})

# ---- scene (TOML) ----------------------------------------------------------------
file(GLOB_RECURSE PARTSIM_SCENE_SOURCES CONFIGURE_DEPENDS src/scene/*.cpp)
add_library(partsim_scene STATIC ${PARTSIM_SCENE_SOURCES})
target_link_libraries(partsim_scene PUBLIC partsim_sim)
# toml++ from its headers only: src/scene/toml_impl.cpp compiles the parser with partsim's own
# internal checks (src/scene/toml.h says why); Debian's libtomlplusplus.so is not linked.
get_target_property(PARTSIM_TOML_INCLUDE tomlplusplus::tomlplusplus INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(partsim_scene SYSTEM PRIVATE ${PARTSIM_TOML_INCLUDE})

# ---- render (GLM; OSMesa/EGL opened at run time; shaders embedded at build time) -----
file(GLOB PARTSIM_SHADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*.glsl)
set(PARTSIM_SHADERS_CPP ${PROJECT_BINARY_DIR}/generated/shaders_embedded.cpp)
add_custom_command(
  OUTPUT ${PARTSIM_SHADERS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${PARTSIM_SHADERS_CPP} -DSHADER_DIR=${PROJECT_SOURCE_DIR}/shaders
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
  DEPENDS ${PARTSIM_SHADERS} ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
  COMMENT "Embedding GLSL shaders from shaders/")
file(GLOB_RECURSE PARTSIM_RENDER_SOURCES CONFIGURE_DEPENDS src/render/*.cpp)
add_library(partsim_render STATIC ${PARTSIM_RENDER_SOURCES} ${PARTSIM_SHADERS_CPP})
# No GL library is linked: the backends dlopen libOSMesa / libEGL (render/gl_api.h says why).
# GLM is public (render/camera.h includes it); the GL/EGL headers are found in the system
# include path by whoever includes the GL-level headers (gl_api.h, the passes), so they are a
# build-tree detail and not exported.
target_link_libraries(partsim_render PUBLIC partsim_core glm::glm
                      PRIVATE $<BUILD_INTERFACE:partsim_gl_headers> ${CMAKE_DL_LIBS})

# ---- io (stb_image_write, stb_image, libdeflate, FFmpeg libraries) ---------------------
file(GLOB_RECURSE PARTSIM_IO_SOURCES CONFIGURE_DEPENDS src/io/*.cpp)
add_library(partsim_io STATIC ${PARTSIM_IO_SOURCES})
target_link_libraries(partsim_io PUBLIC partsim_core Threads::Threads
                      PRIVATE PkgConfig::STB PkgConfig::LIBAV PkgConfig::LIBDEFLATE ZLIB::ZLIB)

# ---- the library everything links ---------------------------------------------------
add_library(partsim_lib INTERFACE)
target_link_libraries(partsim_lib INTERFACE partsim_scene partsim_sim partsim_solvers
                      partsim_render partsim_io)

set(PARTSIM_LAYER_TARGETS partsim_core partsim_solvers partsim_sim partsim_scene partsim_render
    partsim_io)
foreach(t IN LISTS PARTSIM_LAYER_TARGETS)
  string(REGEX REPLACE "^partsim_" "" layer ${t})
  set_target_properties(${t} PROPERTIES EXPORT_NAME ${layer})
  add_library(partsim::${layer} ALIAS ${t})  # the installed package's names, in-tree too
  if(NOT t STREQUAL "partsim_core")
    add_dependencies(${t} partsim_check_layers)
  endif()
endforeach()
set_target_properties(partsim_lib PROPERTIES EXPORT_NAME partsim)
add_library(partsim::partsim ALIAS partsim_lib)

# ---- the command-line tool -----------------------------------------------------------
file(GLOB PARTSIM_APP_SOURCES CONFIGURE_DEPENDS src/app/*.cpp)
add_executable(partsim ${PARTSIM_APP_SOURCES})
target_link_libraries(partsim PRIVATE partsim_lib CLI11::CLI11)
add_dependencies(partsim partsim_check_layers)

# ---- unity build (PARTSIM_UNITY_BUILD, on in the presets: cmake/UnityBuild.cmake) --------------
if(PARTSIM_UNITY_BUILD)
  include(cmake/UnityBuild.cmake)
  partsim_unity_build(${PROJECT_SOURCE_DIR} partsim_solvers partsim_sim partsim_scene
                      partsim_render partsim_io partsim)
endif()

# ---- install: bin/partsim, the static libraries, headers, CMake package, pkg-config -------
install(TARGETS partsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS ${PARTSIM_LAYER_TARGETS} partsim_lib EXPORT partsimTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
foreach(layer IN ITEMS core solvers sim scene render io)
  install(DIRECTORY src/${layer}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/partsim/${layer}
          FILES_MATCHING PATTERN "*.h")
endforeach()
install(FILES ${PROJECT_BINARY_DIR}/generated/core/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/partsim/core)

set(PARTSIM_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/partsim)
install(EXPORT partsimTargets NAMESPACE partsim:: DESTINATION ${PARTSIM_CMAKE_DIR})
configure_package_config_file(cmake/partsimConfig.cmake.in
  ${PROJECT_BINARY_DIR}/partsimConfig.cmake INSTALL_DESTINATION ${PARTSIM_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/partsimConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/partsimConfig.cmake
        ${PROJECT_BINARY_DIR}/partsimConfigVersion.cmake DESTINATION ${PARTSIM_CMAKE_DIR})

# partsim.pc: the same dependencies as pkg-config modules (every one has a .pc on Debian 12).
set(PARTSIM_PC_REQUIRES "eigen3 >= 3.3, glm, zlib")
foreach(spec IN LISTS PARTSIM_PKG_EXPORT)
  string(REGEX REPLACE "^[^=]*=" "" mods "${spec}")
  string(REPLACE "," ", " mods "${mods}")
  string(APPEND PARTSIM_PC_REQUIRES ", ${mods}")
endforeach()
set(PARTSIM_PC_DL "")
foreach(lib IN LISTS CMAKE_DL_LIBS)
  string(APPEND PARTSIM_PC_DL " -l${lib}")
endforeach()
string(STRIP "${PARTSIM_PC_DL}" PARTSIM_PC_DL)
file(RELATIVE_PATH PARTSIM_PC_TO_PREFIX /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
string(REGEX REPLACE "/$" "" PARTSIM_PC_TO_PREFIX "${PARTSIM_PC_TO_PREFIX}")
configure_file(cmake/partsim.pc.in ${PROJECT_BINARY_DIR}/partsim.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/partsim.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# ---- tests ----------------------------------------------------------------------------
if(PARTSIM_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PARTSIM_BENCH)
  add_subdirectory(bench)
endif()
