#!/usr/bin/env bash
# The benchmark suite, one command: installs the benchmark dependencies, builds Release with
# benchmarks into build-bench/, runs every benchmark (and every scripts/bench-*.sh beside this
# one), and writes the Markdown results table output/bench/results.md. Medians of interleaved
# repetitions, ratios from the same run; never pass/fail. Single-threaded simulation.
# Usage: scripts/bench.sh [--quick]   (--quick: fewer repetitions and steps, ~2 minutes)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
QUICK=0
[ "${1:-}" = "--quick" ] && QUICK=1

scripts/install-deps.sh --bench
LAUNCHER=$(command -v ccache >/dev/null && echo -DCMAKE_CXX_COMPILER_LAUNCHER=ccache || true)
cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=Release -DPARTSIM_BENCH=ON -DPARTSIM_TESTS=OFF $LAUNCHER >/dev/null
cmake --build build-bench -j"$(getconf _NPROCESSORS_ONLN)" --target partsim floor_simulate bench_scaling bench_effects \
  $(grep -q bench_odeint build-bench/Makefile 2>/dev/null && echo bench_odeint) \
  $(grep -q bench_odeint_avx2 build-bench/Makefile 2>/dev/null && echo bench_odeint_avx2) \
  $(grep -q bench_cloth_bullet build-bench/Makefile 2>/dev/null && echo bench_cloth_bullet)

OUT=output/bench
mkdir -p "$OUT"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
B=build-bench/bench
export OMP_NUM_THREADS=1 PARTSIM_THREADS=1  # single-threaded, whatever the build offers
REPS=3
[ $QUICK = 1 ] && REPS=1

# --- 1M particles, whole process: partsim simulate against the floor ----------------------
source "$ROOT/scripts/bench-scene.inc"  # scene COUNT DURATION
N=1000000
STEPS=1000
[ $QUICK = 1 ] && STEPS=200
scene $N "$(awk "BEGIN{print $STEPS/1000}")" > "$WORK/p1m.toml"
timed() {  # timed LABEL CMD...: appends "LABEL wall user rss_kb" to $WORK/times
  local label=$1; shift
  /usr/bin/time -f "$label %e %U %M" -a -o "$WORK/times" "$@" > "$WORK/$label.out"
}
: > "$WORK/times"
echo "bench: 1M particles x $STEPS steps, partsim simulate vs floor ($REPS interleaved runs each)"
for r in $(seq $REPS); do
  timed floor $B/floor_simulate "$WORK/p1m.toml"
  timed partsim build-bench/partsim simulate "$WORK/p1m.toml" --quiet
done
med() {  # med LABEL FIELD: median of a column of $WORK/times
  awk -v l="$1" -v f="$2" '$1 == l {print $f}' "$WORK/times" | sort -g |
    awk '{a[NR] = $1} END {print (NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2)}'
}
FW=$(med floor 2); PW=$(med partsim 2); FU=$(med floor 3); PU=$(med partsim 3)
FR=$(med floor 4); PR=$(med partsim 4)
EF=$(grep -o 'energy.*' "$WORK/floor.out"); EP=$(grep -o 'energy.*' "$WORK/partsim.out")
ROW1=$(awk -v fw="$FW" -v pw="$PW" -v fu="$FU" -v pu="$PU" -v s="$STEPS" 'BEGIN {
  r = pw / fw; printf "| 1M particles, gravity + drag + ground plane, symplectic-euler, doubles, whole `partsim simulate` process (parse, place with `[[particles]]`, %d steps) | hand-written SoA floor (`floor_simulate`, same parse, placement and arithmetic) | %.2f s (user %.2f s) | %.2f s (user %.2f s) | %.2f× (user %.2f×) | ≤ 1.5× | %s |", s, pw, pu, fw, fu, r, pu / fu, (r <= 1.5 ? "met" : "not met") }')

# --- 1M particles at rest: the same process on a heap that falls and comes to rest ----------
# bench/scenes/rest-1m.toml (1000 steps of 10 ms; every particle rests on the plane from about
# 2 s on, most of them sticking) against the floor doing the same resting-contact physics.
# The cost per particle-step at rest and in flight, from user CPU time differences: the rest
# scene's last 800 steps (10 s run minus a 2 s run) and the flight scene's last 4/5 of its
# steps (1000 minus 200), which leaves out parsing, placement and loading.
REST="$ROOT/bench/scenes/rest-1m.toml"
RSTEPS=1000
if [ $QUICK = 1 ]; then
  sed 's/^duration = .*/duration = 3.0/' "$REST" > "$WORK/rest.toml"
  REST="$WORK/rest.toml"
  RSTEPS=300
fi
FSTEPS=$((STEPS >= 1000 ? 200 : 100))  # the flight scene's short run (whole frames of 0.1 s)
scene $N "$(awk "BEGIN{print $FSTEPS/1000}")" > "$WORK/p1m-short.toml"
echo "bench: 1M particles at rest, partsim simulate vs floor ($REPS interleaved runs each)"
for r in $(seq $REPS); do
  timed rfloor $B/floor_simulate "$REST"
  timed rpartsim build-bench/partsim simulate "$REST" --quiet
  timed rpartsim2s build-bench/partsim simulate "$REST" --duration 2 --quiet
  timed partsimshort build-bench/partsim simulate "$WORK/p1m-short.toml" --quiet
done
RFW=$(med rfloor 2); RPW=$(med rpartsim 2); RFU=$(med rfloor 3); RPU=$(med rpartsim 3)
REF=$(grep -o 'energy.*' "$WORK/rfloor.out"); REP=$(grep -o 'energy.*' "$WORK/rpartsim.out")
NS_REST=$(awk -v a="$RPU" -v b="$(med rpartsim2s 3)" -v s="$RSTEPS" -v n=$N \
  'BEGIN { printf "%.1f", (a - b) / ((s - 200) * n) * 1e9 }')
NS_FLIGHT=$(awk -v a="$PU" -v b="$(med partsimshort 3)" -v s="$STEPS" -v f=$FSTEPS -v n=$N \
  'BEGIN { printf "%.1f", (a - b) / ((s - f) * n) * 1e9 }')
ROW1R=$(awk -v fw="$RFW" -v pw="$RPW" -v fu="$RFU" -v pu="$RPU" -v s="$RSTEPS" 'BEGIN {
  r = pw / fw; printf "| 1M particles falling to rest on a plane (`bench/scenes/rest-1m.toml`: gravity + drag, restitution 0.5, friction 0.2, symplectic-euler, %d steps of 10 ms; all at rest from ~2 s on), whole `partsim simulate` process | `floor_simulate`: the same resting-contact physics (cancelled normal force, Coulomb friction, sticking), hand-written SoA | %.2f s (user %.2f s) | %.2f s (user %.2f s) | %.2f× (user %.2f×) | ≤ 1.5× | %s |", s, pw, pu, fw, fu, r, pu / fu, (r <= 1.5 ? "met" : "not met") }')

# --- peak memory against particle count (whole process, 100 steps) --------------------------
echo "bench: peak RSS against particle count"
RSS_ROWS=""
for n in 10000 100000 1000000 4000000; do
  scene $n 0.1 > "$WORK/rss.toml"
  /usr/bin/time -f "%M" -o "$WORK/rss" build-bench/partsim simulate "$WORK/rss.toml" --quiet > /dev/null
  kb=$(cat "$WORK/rss")
  RSS_ROWS+=$(awk -v n=$n -v kb="$kb" 'BEGIN { s = n * 48 / 1e6; printf "| %d | %.1f MB | %.1f MB | %.2f |\n", n, kb / 1024, s, kb * 1024 / 1e6 / s }')$'\n'
done

# --- the other rows ---------------------------------------------------------------------------
ROW2="| 100k particles, gravity + drag, rk4, 1000 steps | Boost.Odeint | — | — | — | ≤ 0.5× | not built (libboost-dev missing) |"
if [ -x $B/bench_odeint ]; then
  echo "bench: rk4 vs Boost.Odeint"
  $B/bench_odeint 100000 $([ $QUICK = 1 ] && echo 200 || echo 1000) $REPS | tee "$WORK/odeint.out"
  ROW2=$(grep '^| ' "$WORK/odeint.out")
  if [ -x $B/bench_odeint_avx2 ] && grep -qw avx2 /proc/cpuinfo; then
    echo "bench: rk4 vs Boost.Odeint compiled with -mavx2"
    $B/bench_odeint_avx2 100000 $([ $QUICK = 1 ] && echo 200 || echo 1000) $REPS |
      tee "$WORK/odeint_avx2.out"
    ROW2+=$'\n'$(grep '^| ' "$WORK/odeint_avx2.out")
  fi
fi
ROW3="| 64×64 cloth | Bullet btSoftBody | — | — | — | ≤ 1.0× | not built (libbullet-dev missing) |"
if [ -x $B/bench_cloth_bullet ]; then
  echo "bench: cloth vs Bullet"
  $B/bench_cloth_bullet $([ $QUICK = 1 ] && echo 60 || echo 240) $REPS | tee "$WORK/cloth.out"
  ROW3=$(grep '^| ' "$WORK/cloth.out")
fi
echo "bench: scaling"
$B/bench_scaling $([ $QUICK = 1 ] && echo particles || echo all) | tee "$WORK/scaling.out"
echo "bench: bench_effects (Google Benchmark)"
$B/bench_effects --benchmark_repetitions=$((REPS + 2)) --benchmark_report_aggregates_only=true \
  --benchmark_format=console 2>/dev/null | tee "$WORK/effects.out"
EFFECTS_ROWS=$(awk '/_median/ {printf "| `%s` | %s %s |\n", $1, $2, $3}' "$WORK/effects.out")

{
  echo "# partsim benchmark results"
  echo
  echo "$(date -u '+%Y-%m-%d %H:%M UTC'), $(getconf _NPROCESSORS_ONLN) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)), load average at start: $(cut -d' ' -f1-3 /proc/loadavg). Release build (\`build-bench/\`), single-threaded simulation; medians of $REPS interleaved runs; ratio = partsim / comparison (lower is better)."
  echo
  echo "| workload | compared with | partsim | comparison | ratio | goal | goal met |"
  echo "|---|---|---|---|---|---|---|"
  echo "$ROW1"
  echo "$ROW1R"
  echo "$ROW2"
  echo "$ROW3"
  echo
  echo "Energy at the end of the 1M run — partsim: \`$EP\`; floor: \`$EF\` (the same arithmetic gives the same energy)."
  echo "Energy at the end of the 1M run at rest — partsim: \`$REP\`; floor: \`$REF\`."
  echo "partsim's cost per particle-step (user CPU; the rest scene's last $((RSTEPS - 200)) steps, the flight scene's last $((STEPS - FSTEPS))): at rest $NS_REST ns, in flight $NS_FLIGHT ns."
  echo "Peak RSS of the 1M run: partsim $(awk -v k="$PR" 'BEGIN{printf "%.0f", k/1024}') MB, floor $(awk -v k="$FR" 'BEGIN{printf "%.0f", k/1024}') MB."
  echo
  echo "## Cost growth"
  echo
  grep '^|' "$WORK/scaling.out" || true
  echo
  echo "## Peak memory (whole \`partsim simulate\` process, 100 steps) against particle count"
  echo
  echo "| particles | peak RSS | state x, v (48 B/particle) | RSS / state |"
  echo "|---|---|---|---|"
  printf "%s" "$RSS_ROWS"
  echo
  echo "## bench_effects (100k particles, one World step; Google Benchmark medians)"
  echo
  echo "| benchmark | time per step |"
  echo "|---|---|"
  echo "$EFFECTS_ROWS"
} > "$OUT/results.md"

# --- other suites: every scripts/bench-*.sh, run with the results file as its argument (and
# in BENCH_RESULTS). One that appends to the file adds its own section; otherwise its stdout's
# Markdown lines (headings and table rows) are appended here.
for extra in "$ROOT"/scripts/bench-*.sh; do
  [ -f "$extra" ] || continue
  echo "bench: $extra"
  before=$(wc -c < "$OUT/results.md")
  status=0
  BENCH_RESULTS="$ROOT/$OUT/results.md" bash "$extra" "$ROOT/$OUT/results.md" | tee "$WORK/extra.out" || status=$?
  if [ "$(wc -c < "$OUT/results.md")" = "$before" ]; then
    { echo; grep -E '^(#|\|)' "$WORK/extra.out" || true; } >> "$OUT/results.md"
  fi
  [ $status = 0 ] || printf '\n%s failed (exit %s)\n' "$(basename "$extra")" $status >> "$OUT/results.md"
done
echo "bench: wrote $OUT/results.md"
