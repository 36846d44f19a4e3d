# A project outside the partsim tree that uses an installed partsim through its CMake package
# (tests/install/run.sh configures it with CMAKE_PREFIX_PATH=<the install prefix>).
cmake_minimum_required(VERSION 3.22)
project(partsim_consumer LANGUAGES CXX)

find_package(partsim 0.1 REQUIRED)
# The package must come from the prefix under test, not from some other installed copy.
if(DEFINED EXPECT_PREFIX)
  get_filename_component(found "${partsim_DIR}" REALPATH)
  get_filename_component(expect "${EXPECT_PREFIX}" REALPATH)
  string(FIND "${found}/" "${expect}/" at)
  if(NOT at EQUAL 0)
    message(FATAL_ERROR "partsim found in ${partsim_DIR}, not under ${EXPECT_PREFIX}")
  endif()
endif()
message(STATUS "partsim ${partsim_VERSION} from ${partsim_DIR}")

# One compile, two links: with the scene layer alone (its link interface must be complete)
# and with partsim::partsim, every layer.
add_library(fall_obj OBJECT fall.cpp)
target_link_libraries(fall_obj PUBLIC partsim::scene)
target_compile_definitions(fall_obj PRIVATE PARTSIM_EXPECTED_VERSION="${partsim_VERSION}")
add_executable(fall_scene)
target_link_libraries(fall_scene PRIVATE fall_obj)
add_executable(fall_all)
target_link_libraries(fall_all PRIVATE fall_obj partsim::partsim)
