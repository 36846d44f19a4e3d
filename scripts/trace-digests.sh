#!/usr/bin/env bash
# Prints one line per shipped scene and integrator: the SHA-256 of its full-length trace (the cloth scenes with dopri5: their first 0.5 s)
# (`partsim simulate --trace`) and the exit status, so that two builds can be compared for
# byte-identical behaviour (a refactoring must leave every line unchanged).
# Usage: scripts/trace-digests.sh [PARTSIM_BINARY]   (default: build/partsim)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${1:-build/partsim}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
for scene in scenes/*.toml; do
  for method in euler midpoint rk4 symplectic-euler verlet implicit-euler dopri5; do
    rc=0
    extra=()
    # dopri5 on the stiff cloths takes thousands of tiny steps per second (> 10 minutes for a
    # whole scene): their first half second is compared instead.
    case "$method $(basename "$scene")" in "dopri5 cloth.toml" | "dopri5 cloth-fold.toml") extra=(--duration 0.5) ;; esac
    "$BIN" simulate "$scene" --integrator "$method" "${extra[@]}" --trace "$WORK/t.csv" --quiet \
      > /dev/null 2> "$WORK/err" || rc=$?
    digest=$( [ -f "$WORK/t.csv" ] && sha256sum < "$WORK/t.csv" | cut -c1-16 || echo none)
    echo "$(basename "$scene" .toml) $method exit=$rc $digest"
    rm -f "$WORK/t.csv"
  done
done
