# partsim_unity_build(ROOT TARGET...): compiles each TARGET as a few combined sources (CMake's
# UNITY_BUILD, 8 source files to a combined one). Most of a source file's compile time is parsing
# Eigen, the standard library and partsim's headers, which a combined source parses once
# (docs/notes-app.md "CI time"); the code and the flags are the same. ROOT is partsim's source
# folder (the fuzzer's project, tests/fuzz/, names src/ files from its own folder).
#
# The files below are compiled on their own: their file-local names (anonymous namespace) repeat
# another file's (kPi, dot, unit, trim, format, Reference, kHuge), or a class of theirs holds
# file-local types (renderer.cpp's and png_sink.cpp's Impl: -Wsubobject-linkage in a combined
# source), or the file defines a macro before its includes (toml_impl.cpp: TOML_IMPLEMENTATION
# compiles toml++ there, once). A new clash shows as a "redefinition" error in the unity build:
# rename the name, or add the file here.
set(PARTSIM_UNITY_SEPARATE
    src/sim/forces/fields.cpp src/sim/velocity_field.cpp src/sim/particle_contacts.cpp
    src/scene/toml_impl.cpp
    src/render/renderer.cpp src/render/sphere_pass.cpp src/render/surface_pass.cpp
    src/io/png_sink.cpp
    src/app/cmd_gallery.cpp src/app/overlay.cpp src/app/scene_study.cpp src/app/study.cpp)

function(partsim_unity_build root)
  set_target_properties(${ARGN} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
  list(TRANSFORM PARTSIM_UNITY_SEPARATE PREPEND ${root}/ OUTPUT_VARIABLE separate)
  set_source_files_properties(${separate} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
endfunction()
