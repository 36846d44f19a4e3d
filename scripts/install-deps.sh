#!/usr/bin/env bash
# Installs the Debian 12 packages partsim needs, and only those that are missing.
# Idempotent; run as root (or with sudo available).
# Usage: scripts/install-deps.sh [--browser] [--bench] [--slurm]   (--browser: also Debian's
#        chromium, which the gallery's headless-browser test uses; without it that test is
#        skipped; --bench: also what scripts/bench.sh compares with: Boost.Odeint, Bullet, OSMesa
#        headers; --slurm: Slurm (slurmctld, slurmd, the client commands) and munge, for
#        tests/slurm/run.sh, the one-node cluster test)
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config git
  libeigen3-dev          # sim/ and solvers/: vectors, sparse-free CG
  libgl-dev libegl-dev   # render/: GL and EGL headers (no GL library is linked)
  libosmesa6             # render/: --gl osmesa (default), offscreen OpenGL on llvmpipe
  libegl1 libegl-mesa0 libgbm1 libgl1-mesa-dri  # render/: --gl egl (Mesa EGL, llvmpipe)
  libglm-dev             # render/: camera matrices
  libstb-dev             # io/: stb_image_write (PNG frames), stb_image (PNG read for diff/tests), stb_easy_font (labels)
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev  # io/: H.264 MP4 in-process
  libavfilter-dev        # io/: the GIF's palette (palettegen, paletteuse: render --gif)
  libx264-dev            # pulls the x264 encoder that libavcodec uses
  libtomlplusplus-dev    # scene/: TOML with line:column source regions
  libcli11-dev           # app/: command line
  zlib1g-dev             # tests: inflate PNG data independently of the writer
  libdeflate-dev         # io/: fast deflate and CRC, plugged into stb_image_write
  libgtest-dev           # tests
  lld                    # tests: the test executables link with lld (tests/CMakeLists.txt)
  libbenchmark-dev       # bench/ (Google Benchmark)
  clang-format           # formatting check
  gnuplot-nox            # partsim study: work-precision plots (skipped without it)
)
for arg in "$@"; do
  case "$arg" in
    --browser) PACKAGES+=(chromium) ;;  # tests/test_gallery.cpp: screenshot + DOM check of index.html
    --bench) PACKAGES+=(libboost-dev libbullet-dev libosmesa6-dev time) ;;  # bench/: Odeint, Bullet soft body, osmesa_floor, /usr/bin/time
    --slurm) PACKAGES+=(slurm-wlm munge) ;;  # tests/slurm/run.sh: a one-node Slurm cluster
  esac
done

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-deps: need root (or sudo) to install: ${missing[*]}" >&2; exit 1
  fi
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
