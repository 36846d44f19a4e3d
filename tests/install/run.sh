#!/usr/bin/env bash
# ctest Install.Package (label "install"): installs the build into a fresh prefix and uses it
# the way someone outside the tree would.
#   1. cmake --install <build> --prefix <tmp>: the expected files are there;
#   2. <tmp>/bin/partsim, run from a folder outside the source tree, renders a copied scene
#      (3 frames at 160x90) and prints the project's version;
#   3. tests/install/consumer (find_package(partsim)) configures, builds and runs: free fall
#      through the scene layer checked against x0 + v0 t + g t²/2;
#   4. the same program built with g++ and `pkg-config --cflags --libs partsim` runs too.
# Usage: run.sh <build dir> <source dir> <version> <libdir> [C++ compiler]
set -euo pipefail
build=$1 src=$2 version=$3 libdir=$4 cxx=${5:-c++}

tmp=$(mktemp -d "${TMPDIR:-/tmp}/partsim-install.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/prefix
start=$(date +%s)
step() { echo "== $1 (at $(( $(date +%s) - start )) s)"; }
fail() { echo "FAIL: $*" >&2; exit 1; }

step "cmake --install $build --prefix $prefix"
cmake --install "$build" --prefix "$prefix" >"$tmp/install.log" || { cat "$tmp/install.log"; fail "install"; }
for f in bin/partsim include/partsim/core/version.h include/partsim/core/frame.h \
    include/partsim/solvers/integrator.h include/partsim/sim/world.h \
    include/partsim/scene/scene_spec.h include/partsim/render/renderer.h include/partsim/io/png.h \
    "$libdir"/cmake/partsim/partsimConfig.cmake "$libdir"/cmake/partsim/partsimConfigVersion.cmake \
    "$libdir"/cmake/partsim/partsimTargets.cmake "$libdir"/pkgconfig/partsim.pc; do
  [ -f "$prefix/$f" ] || fail "not installed: $f"
done
for layer in solvers sim scene render io; do
  [ -f "$prefix/$libdir/libpartsim_$layer.a" ] || fail "not installed: $libdir/libpartsim_$layer.a"
done
# Every installed header compiles on its own, so none of them includes a header left behind.
# (The GL-level render headers need the system's GL/glcorearb.h, like the tree's.)
n=0
for h in $(cd "$prefix/include/partsim" && find . -name '*.h' | sed 's|^\./||' | sort); do
  echo "#include \"$h\"" >>"$tmp/all_headers.cpp"
  n=$((n + 1))
done
"$cxx" -std=c++20 -fsyntax-only -I"$prefix/include/partsim" $(pkg-config --cflags eigen3) \
  "$tmp/all_headers.cpp" || fail "the installed headers do not compile from the prefix alone"
echo "$n installed headers compile from $prefix/include/partsim"

step "the installed partsim, from a folder outside the source tree"
# Nothing it reads at run time may come from the tree: the shaders are embedded in the binary.
for d in shaders scenes tests; do
  if grep -aqF "$src/$d" "$prefix/bin/partsim"; then fail "bin/partsim names $src/$d"; fi
done
mkdir "$tmp/run"
cp "$src/scenes/bounce.toml" "$tmp/run/"
cd "$tmp/run"
got=$("$prefix/bin/partsim" --version)
[ "$got" = "partsim $version" ] || fail "partsim --version printed '$got', expected 'partsim $version'"
"$prefix/bin/partsim" render bounce.toml --duration 0.2 --fps 10 --size 160x90 --no-video -q -o frames
count=$(find frames -name 'frame_*.png' | wc -l)
[ "$count" -eq 3 ] || fail "expected 3 PNG frames (0.2 s at 10 fps, both ends), found $count"
for f in frames/frame_*.png; do
  [ "$(head -c 8 "$f" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "$f is not a PNG"
done
echo "rendered $count PNG frames in $tmp/run/frames"
# The frame cache's manifest records the same version (core/version.h, in src/app/cmd_cache.cpp).
"$prefix/bin/partsim" simulate bounce.toml --duration 0.1 --fps 10 --cache cache >/dev/null
grep -qx "partsim $version" cache/manifest || fail "cache/manifest does not say 'partsim $version'"

step "CMake consumer: find_package(partsim) with CMAKE_PREFIX_PATH=$prefix"
cmake -S "$src/tests/install/consumer" -B "$tmp/consumer" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" -DEXPECT_PREFIX="$prefix" -DCMAKE_CXX_COMPILER="$cxx" \
  >"$tmp/consumer.log" || { cat "$tmp/consumer.log"; fail "consumer configure"; }
grep 'partsim .* from' "$tmp/consumer.log"
cmake --build "$tmp/consumer" -j2 || fail "consumer build"
"$tmp/consumer/fall_scene" || fail "fall_scene (partsim::scene)"
"$tmp/consumer/fall_all" || fail "fall_all (partsim::partsim)"

step "pkg-config consumer: g++ fall.cpp \$(pkg-config --cflags --libs partsim)"
export PKG_CONFIG_PATH="$prefix/$libdir/pkgconfig${PKG_CONFIG_PATH:+:$PKG_CONFIG_PATH}"
pcv=$(pkg-config --modversion partsim)
[ "$pcv" = "$version" ] || fail "pkg-config --modversion partsim: '$pcv', expected '$version'"
# shellcheck disable=SC2046  # the flags are meant to split
"$cxx" -std=c++20 -O1 -DPARTSIM_EXPECTED_VERSION="\"$pcv\"" "$src/tests/install/consumer/fall.cpp" \
  -o "$tmp/fall_pc" $(pkg-config --cflags --libs partsim) || fail "pkg-config build"
"$tmp/fall_pc" || fail "fall_pc (pkg-config)"
step "install test passed"
