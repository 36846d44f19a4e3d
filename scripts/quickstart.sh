#!/usr/bin/env bash
# The first README command: installs what is missing (Debian 12), builds partsim, and
# renders scenes/fountain.toml into output/fountain/ (301 PNG frames + fountain.mp4).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build --target partsim -j"$(nproc)"
./build/partsim render scenes/fountain.toml
