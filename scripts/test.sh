#!/usr/bin/env bash
# The second README command: builds partsim with warnings as errors and runs the whole
# test suite (CTest). Extra arguments go to ctest (e.g. -R Cli, -L unit).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --browser  # + Chromium, for the gallery's browser test
# The release presets (CMakePresets.json): build/, Release, warnings as errors.
cmake --preset release
cmake --build --preset release -j"$(nproc)"
ctest --preset release -j"$(nproc)" "$@"
