# cmake -P script: the layering check. Every header is included relative to src/
# ("sim/world.h"), so include directories cannot stop src/sim/ from including "render/...";
# this script does. It reads every #include "x/..." (and <x/...> where x is a layer) in
# src/<layer>/**, and fails, naming file:line and the edge, when <layer> -> x is not allowed.
#
# Inputs:  ROOT  the tree that holds src/ (default: the folder above this script's)
#          STAMP a file to touch when the check passes (optional; the build's ALL target
#                uses it so the check re-runs only when a source changes)
#
# The allowed edges (DESIGN.md, "one direction only"). This table is the single source of the
# rule; CMakeLists.txt and the tests refer to it rather than repeating it:
#
#   layer     may include
#   core      core
#   solvers   core solvers
#   sim       core solvers sim
#   scene     core solvers sim scene
#   render    core render
#   io        core io
#   app       anything (every layer)
#
# A folder under src/ that is not in the table fails the check (add it here first), and so
# does a quoted include whose first component is not a layer ("../render/x.h" included from
# src/sim/ would otherwise slip past).
cmake_minimum_required(VERSION 3.22)

set(allowed_core core)
set(allowed_solvers core solvers)
set(allowed_sim core solvers sim)
set(allowed_scene core solvers sim scene)
set(allowed_render core render)
set(allowed_io core io)
set(allowed_app core solvers sim scene render io app)
set(layers core solvers sim scene render io app)

if(NOT ROOT)
  get_filename_component(ROOT "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)
endif()
if(NOT IS_DIRECTORY "${ROOT}/src")
  message(FATAL_ERROR "CheckLayers: ${ROOT}/src is not a folder (pass -DROOT=<tree>)")
endif()

set(problems "")
set(nfiles 0)
file(GLOB entries LIST_DIRECTORIES true RELATIVE "${ROOT}/src" "${ROOT}/src/*")
list(SORT entries)
foreach(layer IN LISTS entries)
  if(NOT IS_DIRECTORY "${ROOT}/src/${layer}")
    continue()
  endif()
  if(NOT layer IN_LIST layers)
    string(APPEND problems "${ROOT}/src/${layer}/: error: not a layer of cmake/CheckLayers.cmake's table "
                           "(add it there with the layers it may include)\n")
    continue()
  endif()
  file(GLOB_RECURSE files RELATIVE "${ROOT}" "${ROOT}/src/${layer}/*.h" "${ROOT}/src/${layer}/*.hpp"
       "${ROOT}/src/${layer}/*.cpp" "${ROOT}/src/${layer}/*.cc" "${ROOT}/src/${layer}/*.inl")
  list(SORT files)
  foreach(f IN LISTS files)
    math(EXPR nfiles "${nfiles} + 1")
    file(READ "${ROOT}/${f}" text)
    if(NOT text MATCHES "#[ \t]*include")
      continue()
    endif()
    # One list element per line: drop what CMake's list syntax would read (";" separates,
    # "\" escapes, "[...]" groups across separators), then split at the newlines. Empty
    # lines stay elements, so the index is the line number.
    string(REPLACE ";" "" text "${text}")
    string(REPLACE "\\" "/" text "${text}")
    string(REPLACE "[" "(" text "${text}")
    string(REPLACE "]" ")" text "${text}")
    string(REPLACE "\n" ";" lines "${text}")
    string(REGEX MATCHALL "\n" newlines "${text}")
    list(LENGTH newlines nnewlines)
    list(LENGTH lines nlines)
    math(EXPR nnewlines "${nnewlines} + 1")
    if(NOT nlines EQUAL nnewlines)  # the line numbers would be wrong
      message(FATAL_ERROR "CheckLayers: ${f}: split into ${nlines} lines, not ${nnewlines}")
    endif()
    set(n 0)
    foreach(line IN LISTS lines)
      math(EXPR n "${n} + 1")
      if(NOT line MATCHES "^[ \t]*#[ \t]*include[ \t]*([\"<])([^\">]*)[\">]")
        continue()
      endif()
      set(quote "${CMAKE_MATCH_1}")
      set(path "${CMAKE_MATCH_2}")
      if(NOT path MATCHES "^([^/]+)/")
        continue()  # "x.h": the including file's own folder, or a system header
      endif()
      set(target "${CMAKE_MATCH_1}")
      if(target IN_LIST layers)
        if(NOT target IN_LIST allowed_${layer})
          string(REPLACE ";" " " may "${allowed_${layer}}")
          string(APPEND problems "${ROOT}/${f}:${n}: error: forbidden include ${layer} -> ${target} "
                                 "(${path}); ${layer} may include: ${may}\n")
        endif()
      elseif(quote STREQUAL "\"")
        string(APPEND problems "${ROOT}/${f}:${n}: error: include \"${path}\" does not start with a layer "
                               "folder (headers are included relative to src/, e.g. "
                               "\"core/frame.h\")\n")
      endif()
    endforeach()
  endforeach()
endforeach()

if(problems)
  # Printed as is (FATAL_ERROR would re-wrap the lines), one "file:line: error: ..." each.
  message("${problems}")
  message(FATAL_ERROR "layering check failed (the allowed edges are in cmake/CheckLayers.cmake)")
endif()
if(STAMP)
  file(TOUCH "${STAMP}")
endif()
message(STATUS "layering check: ${nfiles} files under src/, every include follows the layers")
