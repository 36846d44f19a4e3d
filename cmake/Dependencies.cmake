# Finds every dependency; when one is missing, stops with the Debian package to install.
# scripts/install-deps.sh installs all of them.

macro(partsim_missing what debpkg)
  message(FATAL_ERROR
    "partsim: ${what} was not found.\n"
    "  Install the Debian package: apt-get install ${debpkg}\n"
    "  (or run scripts/install-deps.sh, which installs everything partsim needs)")
endmacro()

# pkg_check_modules(<PREFIX> QUIET IMPORTED_TARGET <modules>) for a dependency of the static
# libraries' link interfaces: also recorded (PARTSIM_PKG_EXPORT) so the installed
# partsimConfig.cmake re-creates the same PkgConfig::<PREFIX> target for consumers.
macro(partsim_pkg_check prefix)
  pkg_check_modules(${prefix} QUIET IMPORTED_TARGET ${ARGN})
  string(REPLACE ";" "," _partsim_mods "${ARGN}")
  list(APPEND PARTSIM_PKG_EXPORT "${prefix}=${_partsim_mods}")
endmacro()

find_package(Threads REQUIRED)

find_package(PkgConfig QUIET)
if(NOT PkgConfig_FOUND)
  partsim_missing("pkg-config" "pkg-config")
endif()

find_package(Eigen3 3.3 QUIET NO_MODULE)
if(NOT TARGET Eigen3::Eigen)
  partsim_missing("Eigen3" "libeigen3-dev")
endif()

find_package(glm QUIET)
if(NOT TARGET glm::glm)
  partsim_missing("GLM" "libglm-dev")
endif()

find_package(tomlplusplus 3 QUIET)
if(NOT TARGET tomlplusplus::tomlplusplus)
  partsim_missing("toml++ (tomlplusplus)" "libtomlplusplus-dev")
endif()

find_package(CLI11 2 QUIET)
if(NOT TARGET CLI11::CLI11)
  partsim_missing("CLI11" "libcli11-dev")
endif()

find_package(ZLIB QUIET)
if(NOT ZLIB_FOUND)
  partsim_missing("zlib" "zlib1g-dev")
endif()

partsim_pkg_check(LIBDEFLATE libdeflate)
if(NOT LIBDEFLATE_FOUND)
  partsim_missing("libdeflate (fast deflate for PNG)" "libdeflate-dev")
endif()

# OpenGL: headers only at build time (GL/glcorearb.h, EGL/egl.h); the libraries are opened at
# run time by the backend asked for (--gl): libOSMesa.so.8 (libosmesa6) for osmesa, glvnd's
# libEGL.so.1 (libegl1) with Mesa's libEGL_mesa (libegl-mesa0, which needs libgbm1) and
# llvmpipe's swrast_dri.so (libgl1-mesa-dri) for egl. Either one missing only disables its
# backend, with a message that names the package.
find_path(PARTSIM_GLCOREARB_DIR GL/glcorearb.h)
if(NOT PARTSIM_GLCOREARB_DIR)
  partsim_missing("the OpenGL core header GL/glcorearb.h" "libgl-dev")
endif()
find_path(PARTSIM_EGL_INCLUDE_DIR EGL/eglext.h)
if(NOT PARTSIM_EGL_INCLUDE_DIR)
  partsim_missing("the EGL headers (EGL/egl.h, EGL/eglext.h)" "libegl-dev")
endif()
add_library(partsim_gl_headers INTERFACE)
target_include_directories(partsim_gl_headers INTERFACE ${PARTSIM_GLCOREARB_DIR}
                           ${PARTSIM_EGL_INCLUDE_DIR})
foreach(lib IN ITEMS "OSMesa;libOSMesa.so.8;libosmesa6;--gl osmesa (the default)"
                     "EGL;libEGL.so.1;libegl1 libegl-mesa0 libgl1-mesa-dri;--gl egl")
  list(GET lib 0 name)
  list(GET lib 1 file)
  list(GET lib 2 debpkg)
  list(GET lib 3 flag)
  find_library(PARTSIM_${name}_LIBRARY NAMES ${file})
  if(NOT PARTSIM_${name}_LIBRARY)
    message(WARNING "partsim: ${file} was not found: ${flag} will fail at run time.\n"
                    "  Install the Debian packages: apt-get install ${debpkg}")
  endif()
endforeach()

partsim_pkg_check(STB stb)
if(NOT STB_FOUND)
  partsim_missing("stb (stb_image_write.h)" "libstb-dev")
endif()

partsim_pkg_check(LIBAV libavformat libavcodec libavutil libswscale libavfilter)
if(NOT LIBAV_FOUND)
  partsim_missing("FFmpeg libraries (libavformat, libavcodec, libavutil, libswscale, libavfilter)"
                  "libavformat-dev libavcodec-dev libavutil-dev libswscale-dev libavfilter-dev")
endif()

if(PARTSIM_TESTS)
  find_package(GTest QUIET)
  if(NOT TARGET GTest::gtest_main)
    partsim_missing("GoogleTest" "libgtest-dev")
  endif()
endif()

if(PARTSIM_BENCH)
  find_package(benchmark QUIET)
  if(NOT TARGET benchmark::benchmark)
    partsim_missing("Google Benchmark" "libbenchmark-dev")
  endif()
endif()
