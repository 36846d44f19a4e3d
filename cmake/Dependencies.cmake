# Finds every dependency; when one is missing, stops with the Debian package to install.
# scripts/install-deps.sh installs all of them.

macro(partsim_missing what debpkg)
  message(FATAL_ERROR
    "partsim: ${what} was not found.\n"
    "  Install the Debian package: apt-get install ${debpkg}\n"
    "  (or run scripts/install-deps.sh, which installs everything partsim needs)")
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

pkg_check_modules(LIBDEFLATE QUIET IMPORTED_TARGET libdeflate)
if(NOT LIBDEFLATE_FOUND)
  partsim_missing("libdeflate (fast deflate for PNG)" "libdeflate-dev")
endif()

pkg_check_modules(OSMESA QUIET IMPORTED_TARGET osmesa)
if(NOT OSMESA_FOUND)
  partsim_missing("OSMesa (offscreen Mesa)" "libosmesa6-dev")
endif()

pkg_check_modules(STB QUIET IMPORTED_TARGET stb)
if(NOT STB_FOUND)
  partsim_missing("stb (stb_image_write.h)" "libstb-dev")
endif()

pkg_check_modules(LIBAV QUIET IMPORTED_TARGET libavformat libavcodec libavutil libswscale)
if(NOT LIBAV_FOUND)
  partsim_missing("FFmpeg libraries (libavformat, libavcodec, libavutil, libswscale)"
                  "libavformat-dev libavcodec-dev libavutil-dev libswscale-dev")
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
