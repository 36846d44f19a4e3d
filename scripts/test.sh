#!/usr/bin/env bash
# The second README command: builds partsim with warnings as errors and runs the whole
# test suite (CTest). Extra arguments go to ctest (e.g. -R Cli, -L unit).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --browser  # + Chromium, for the gallery's browser test
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPARTSIM_WERROR=ON
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)" "$@"
