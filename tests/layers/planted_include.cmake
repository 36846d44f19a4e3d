# cmake -P script (ctest Layers.PlantedIncludeFails): the layering check must fail on a
# forbidden include. Copies src/ to WORK, checks the clean copy passes, plants four
# violations the check must each name (file:line and the edge), and expects exactly those.
# Inputs: SOURCE_DIR (the partsim tree), WORK (a scratch folder, emptied first).
cmake_minimum_required(VERSION 3.22)
set(checker "${SOURCE_DIR}/cmake/CheckLayers.cmake")

function(run_check rc_var out_var)
  execute_process(COMMAND "${CMAKE_COMMAND}" -DROOT=${WORK} -P "${checker}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  set(${rc_var} "${rc}" PARENT_SCOPE)
  set(${out_var} "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
file(COPY "${SOURCE_DIR}/src" DESTINATION "${WORK}")

run_check(rc out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the unmodified copy of src/ fails the check:\n${out}")
endif()

# Each planted file: line 1 a comment, line 2 an allowed include, line 3 the forbidden one.
set(cases
  "src/sim/planted.cpp|#include \"core/frame.h\"|#include \"render/renderer.h\"|forbidden include sim -> render"
  "src/sim/fast/planted.h|#include \"solvers/integrator.h\"|#include \"io/png.h\"|forbidden include sim -> io"
  "src/solvers/planted.cpp|#include \"core/frame.h\"|#include <sim/world.h>|forbidden include solvers -> sim"
  "src/render/planted.h|#include \"render/camera.h\"|#include \"../scene/scene_spec.h\"|include \"../scene/scene_spec.h\" does not start with a layer")
foreach(c IN LISTS cases)
  string(REPLACE "|" ";" parts "${c}")
  list(GET parts 0 file)
  list(GET parts 1 ok)
  list(GET parts 2 bad)
  file(WRITE "${WORK}/${file}" "// planted by tests/layers/planted_include.cmake\n${ok}\n${bad}\n")
endforeach()

run_check(rc out)
message(STATUS "check output:\n${out}")
if(rc EQUAL 0)
  message(FATAL_ERROR "the layering check passed a tree with forbidden includes")
endif()
foreach(c IN LISTS cases)
  string(REPLACE "|" ";" parts "${c}")
  list(GET parts 0 file)
  list(GET parts 3 what)
  string(FIND "${out}" "${WORK}/${file}:3: error: ${what}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "the check did not report ${file}:3: ${what}")
  endif()
endforeach()
string(REGEX MATCHALL ": error: " errors "${out}")
list(LENGTH errors nerrors)
if(NOT nerrors EQUAL 4)
  message(FATAL_ERROR "expected 4 errors (the planted ones), the check reported ${nerrors}")
endif()
message(STATUS "the layering check fails on each planted include, naming file:line and edge")
