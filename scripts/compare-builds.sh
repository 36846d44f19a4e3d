#!/usr/bin/env bash
# compare-builds.sh — two builds of partsim side by side: a refactoring must keep every
# benchmark of scripts/bench.sh within 3 % of the code before it, measured on the same machine
# in the same run. Builds nothing: give it two existing Release builds with PARTSIM_BENCH=ON
# (each holding ./partsim and ./bench/{floor_simulate,bench_effects,bench_scaling,bench_odeint,
# bench_cloth_bullet}).
#
# Usage: scripts/compare-builds.sh OLD_BUILD_DIR NEW_BUILD_DIR [--quick]
#   e.g. scripts/compare-builds.sh /work/base/build /work/main/build
#   --quick   one round and fewer steps (a smoke run, ~2 minutes; not for deciding anything)
# Environment: COMPARE_REPS (rounds, default 3; 1 with --quick),
#   COMPARE_ONLY (a space-separated subset of: simulate odeint cloth scaling-particles
#   scaling-cloth effects; default all six; --quick leaves out scaling-cloth unless named here)
#
# For each workload the OLD and NEW binaries run interleaved — old, new, old, new, ... REPS
# rounds — with OMP_NUM_THREADS=1 PARTSIM_THREADS=1 as in bench.sh; each side's value is the
# median of its rounds. Only partsim's own numbers are compared (the reference programs —
# floor, Boost.Odeint, Bullet — that the benchmarks also run are ignored). All are times:
# lower is better; "within 3 %" means new/old <= 1.03 (faster is within).
#  simulate           `partsim simulate` of bench.sh's generated scene: 1M particles, gravity +
#                     drag + ground plane, symplectic Euler, dt = 1 ms, 1000 steps (200 with
#                     --quick; bench.sh: 1000): process wall time, its user CPU time, and the
#                     "simulate" phase of partsim's own summary (the step loop, set-up excluded).
#  odeint             bench_odeint 100000 500 1 (--quick: 200 steps; bench.sh: 1000 steps, 3
#                     reps in one process): the "partsim rk4" time.
#  cloth              bench_cloth_bullet 40 1 (--quick: 20 steps; bench.sh: 240, 3 reps): the
#                     ms/step of the "multilevel + warm start (the defaults)" configurations at
#                     CG 3e-2, 1e-2, 1e-3, 1e-4, one thread (each process also runs its Bullet
#                     sweep and its CG 1e-10 reference, untimed here — most of its run time).
#  scaling-particles  bench_scaling particles (as bench.sh; median of 3 inside each process):
#                     ns per particle-step at 10k, 100k, 1M and 4M particles.
#  scaling-cloth      bench_scaling cloth (as bench.sh's full run; not in bench.sh --quick,
#                     nor here with --quick): ms/step of every cloth row, 16² to 128², three
#                     preconditioners (about 75 s a process on a busy 2-core machine).
#  effects            bench_effects --benchmark_filter=^BM_PartsimWorld, REPS + 2 repetitions
#                     a process (as bench.sh): the medians of BM_PartsimWorld/100000 and
#                     BM_PartsimWorldBesideUnusedEffects/100000: the Time column (as bench.sh)
#                     and the CPU column (less disturbed by other load on a shared machine).
# Full run: about 14 minutes on a 2-core machine shared with others (load ~8); --quick: ~2.
# Writes the Markdown table to stdout and output/bench/compare.md, each program's raw output
# to output/bench/compare-raw/; progress goes to stderr. Exit status: 0 when the comparison
# ran (whatever the ratios), 2 on bad arguments; never pass/fail.
set -uo pipefail

usage() { sed -n 's/^# \{0,1\}//; 8,10p' "$0" >&2; exit 2; }

QUICK=0
ARGS=()
for a in "$@"; do
  case $a in
    --quick) QUICK=1 ;;
    -h|--help) usage ;;
    *) ARGS+=("$a") ;;
  esac
done
[ ${#ARGS[@]} = 2 ] || usage
DIR=()
for d in "${ARGS[@]}"; do
  [ -d "$d" ] || { echo "compare-builds.sh: $d: not a directory" >&2; exit 2; }
  DIR+=("$(cd "$d" && pwd)")
done
OLD=${DIR[0]} NEW=${DIR[1]}

cd "$(dirname "$0")/.."
OUT=output/bench
RAW=$OUT/compare-raw
mkdir -p "$OUT" "$RAW"
rm -f "$RAW"/*
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
export OMP_NUM_THREADS=1 PARTSIM_THREADS=1  # single-threaded, whatever the build offers

REPS=${COMPARE_REPS:-$([ $QUICK = 1 ] && echo 1 || echo 3)}
ONLY=${COMPARE_ONLY:-$([ $QUICK = 1 ] && echo simulate odeint cloth scaling-particles effects ||
  echo simulate odeint cloth scaling-particles scaling-cloth effects)}
SIM_STEPS=$([ $QUICK = 1 ] && echo 200 || echo 1000)
ODEINT_STEPS=$([ $QUICK = 1 ] && echo 200 || echo 500)
CLOTH_STEPS=$([ $QUICK = 1 ] && echo 20 || echo 40)
EFFECTS_REPS=$((REPS + 2))
LOAD_START=$(cut -d' ' -f1-3 /proc/loadavg)
stamps() {  # modification times of both builds' programs: a rebuild during the run shows
  local d
  for d in "$OLD" "$NEW"; do
    stat -c '%n %Y' "$d/partsim" "$d"/bench/{floor_simulate,bench_effects,bench_scaling,bench_odeint,bench_cloth_bullet} 2>/dev/null
  done
}
STAMPS_START=$(stamps)
T_START=$(date +%s)

# $WORK/order: the table's rows in order, "row<TAB>key<TAB>label<TAB>printf format" or
# "note<TAB>label<TAB>text"; $WORK/vals: "key<TAB>old|new<TAB>value", one line per round.
: > "$WORK/order"
: > "$WORK/vals"
row() { printf 'row\t%s\t%s\t%s\n' "$1" "$2" "$3" >> "$WORK/order"; }
note() { printf 'note\t%s\t%s\n' "$1" "$2" >> "$WORK/order"; }
val() { [ -n "$3" ] && printf '%s\t%s\t%s\n' "$1" "$2" "$3" >> "$WORK/vals"; }
skipped() { note "$1" "not run ($([ -n "${COMPARE_ONLY:-}" ] && echo "not in COMPARE_ONLY" || echo "left out with --quick"))"; }
want() { [[ " $ONLY " == *" $1 "* ]]; }
say() { echo "bench-compare: $*" >&2; }

# have LABEL REL...: both build dirs hold every program REL (else a note row and false).
have() {
  local label=$1 rel d missing=""; shift
  for rel in "$@"; do
    for d in "$OLD" "$NEW"; do [ -x "$d/$rel" ] || missing+=" $d/$rel"; done
  done
  [ -z "$missing" ] && return 0
  note "$label" "skipped: missing$missing"
  say "skipping $label: missing$missing"
  return 1
}

# rounds NAME CMD...: REPS rounds of CMD run with the old and then the new build, interleaved;
# "@" in CMD stands for the build dir. Each output goes to $RAW/NAME.SIDE.ROUND; on failure
# $WORK/failed gets "NAME SIDE ROUND STATUS". Calls parse_NAME FILE SIDE after each run.
rounds() {
  local name=$1 r side d status t0=$(date +%s); shift
  for r in $(seq "$REPS"); do
    for side in old new; do
      [ $side = old ] && d=$OLD || d=$NEW
      say "$name: round $r/$REPS, $side"
      local cmd=("${@//@/$d}")
      status=0
      "${cmd[@]}" > "$RAW/$name.$side.$r" 2>&1 || status=$?
      if [ $status != 0 ]; then
        echo "$name $side $r $status" >> "$WORK/failed"
        say "$name ($side, round $r) exited $status; see $RAW/$name.$side.$r"
      fi
      "parse_$name" "$RAW/$name.$side.$r" $side
    done
  done
  say "$name: $(( $(date +%s) - t0 )) s"
}
failed_note() {  # failed_note NAME LABEL: a note row when some run of NAME failed
  [ -f "$WORK/failed" ] && grep -q "^$1 " "$WORK/failed" &&
    note "$2" "some runs failed (exit status): $(awk -v n="$1" '$1 == n {printf "%s%s round %s: %s", s, $2, $3, $4; s = ", "}' "$WORK/failed"); output in \`$RAW/\`"
  return 0
}

# --- simulate: 1M particles, whole `partsim simulate` process ------------------------------
source scripts/bench-scene.inc  # scene COUNT DURATION: bench.sh's scene
timed() {  # timed CMD...: CMD's stdout and stderr, then a line "@time wall user rss_kb"
  /usr/bin/time -f "@time %e %U %M" -o "$WORK/time" "$@" 2>&1
  local status=$?
  cat "$WORK/time"
  return $status
}
parse_simulate() {
  val sim_wall "$2" "$(awk '$1 == "@time" {print $2}' "$1")"
  val sim_user "$2" "$(awk '$1 == "@time" {print $3}' "$1")"
  val sim_loop "$2" "$(awk '$1 == "simulate" && $3 == "s" {print $2; exit}' "$1")"
  awk '$1 == "@time" {print $4}' "$1" >> "$WORK/sim_rss.$2"
  grep -o 'energy.*' "$1" | head -1 > "$WORK/sim_energy.$2"
}
if want simulate && have "1M \`partsim simulate\`" partsim; then
  scene 1000000 "$(awk -v s=$SIM_STEPS 'BEGIN {print s / 1000}')" > "$WORK/p1m.toml"
  L="1M particles, gravity + drag + ground plane, symplectic-euler, $SIM_STEPS steps, \`partsim simulate\`"
  row sim_wall "$L: process wall time" "%.2f s"
  row sim_user "$L: process user CPU time" "%.2f s"
  row sim_loop "$L: its \"simulate\" phase (step loop)" "%.3f s"
  rounds simulate timed @/partsim simulate "$WORK/p1m.toml" --quiet
  failed_note simulate "1M \`partsim simulate\`"
elif ! want simulate; then
  skipped "1M \`partsim simulate\`"
fi

# --- odeint: partsim's rk4 in bench_odeint ----------------------------------------------------
parse_odeint() {
  val odeint "$2" "$(awk '/^ *partsim rk4 / {for (i = 1; i < NF; ++i) if ($(i + 1) == "s") {print $i; exit}}' "$1")"
}
if want odeint && have bench_odeint bench/bench_odeint; then
  row odeint "bench_odeint: 100k particles, gravity + drag, rk4, $ODEINT_STEPS steps, partsim's time" "%.3f s"
  rounds odeint @/bench/bench_odeint 100000 $ODEINT_STEPS 1
  failed_note odeint bench_odeint
elif ! want odeint; then
  skipped "bench_odeint"
fi

# --- cloth: partsim's default configurations in bench_cloth_bullet ----------------------------
parse_cloth() {
  awk -v side="$2" '/multilevel \+ warm start \(the defaults\):/ {
      tol = $1; sub(/,$/, "", tol)
      for (i = 1; i < NF; ++i) if ($(i + 1) == "ms/step,") {printf "cloth_%s\t%s\t%s\n", tol, side, $i; break}
    }' "$1" >> "$WORK/vals"
}
if want cloth && have bench_cloth_bullet bench/bench_cloth_bullet; then
  for tol in 3e-02 1e-02 1e-03 1e-04; do
    row cloth_$tol "bench_cloth_bullet: 64×64 cloth, implicit-euler, multilevel + warm start (the defaults), CG $tol, $CLOTH_STEPS steps, 1 thread, partsim's time" "%.3f ms/step"
  done
  rounds cloth @/bench/bench_cloth_bullet $CLOTH_STEPS 1
  failed_note cloth bench_cloth_bullet
elif ! want cloth; then
  skipped "bench_cloth_bullet"
fi

# --- scaling-particles / scaling-cloth: bench_scaling's rows ----------------------------------
parse_scaling_particles() {
  awk -F'|' -v side="$2" '$2 ~ /^ *[0-9]+ *$/ && NF >= 5 {
      n = $2; v = $4; gsub(/ /, "", n); gsub(/ /, "", v); printf "scal_p_%s\t%s\t%s\n", n, side, v
    }' "$1" >> "$WORK/vals"
}
parse_scaling_cloth() {
  awk -F'|' -v side="$2" '$2 ~ /×/ && NF >= 8 {
      c = $2; p = $4; v = $6; gsub(/ /, "", c); gsub(/ /, "", v); sub(/^ +/, "", p); sub(/ +$/, "", p)
      gsub(/ /, "_", p); printf "scal_c_%s_%s\t%s\t%s\n", c, p, side, v
    }' "$1" >> "$WORK/vals"
}
if want scaling-particles && have "bench_scaling particles" bench/bench_scaling; then
  for n in 10000 100000 1000000 4000000; do
    row scal_p_$n "bench_scaling particles: $n particles, symplectic-euler + ground plane, World::step" "%.2f ns/particle-step"
  done
  rounds scaling_particles @/bench/bench_scaling particles
  failed_note scaling_particles "bench_scaling particles"
elif ! want scaling-particles; then
  skipped "bench_scaling particles"
fi
if want scaling-cloth && have "bench_scaling cloth" bench/bench_scaling; then
  for nu in 16 32 64 128; do
    for p in "mass diagonal + warm start" "block Jacobi + warm start" "multilevel + warm start (the defaults)"; do
      row "scal_c_${nu}×${nu}_${p// /_}" "bench_scaling cloth: ${nu}×${nu}, $p, CG 1e-4, $([ $nu -le 64 ] && echo 120 || echo 60) steps" "%.3f ms/step"
    done
  done
  rounds scaling_cloth @/bench/bench_scaling cloth
  failed_note scaling_cloth "bench_scaling cloth"
elif ! want scaling-cloth; then
  skipped "bench_scaling cloth"
fi

# --- effects: Google Benchmark medians of the two partsim benchmarks ---------------------------
parse_effects() {  # the median rows' Time and CPU columns, in µs
  awk -v side="$2" '$1 ~ /^BM_PartsimWorld.*_median$/ {
      name = $1; sub(/_median$/, "", name)
      f = $3 == "ns" ? 1e-3 : $3 == "us" ? 1 : $3 == "ms" ? 1e3 : $3 == "s" ? 1e6 : 0
      if (f) printf "eff_%s\t%s\t%.6g\n", name, side, $2 * f
      f = $5 == "ns" ? 1e-3 : $5 == "us" ? 1 : $5 == "ms" ? 1e3 : $5 == "s" ? 1e6 : 0
      if (f) printf "effcpu_%s\t%s\t%.6g\n", name, side, $4 * f
    }' "$1" >> "$WORK/vals"
}
if want effects && have bench_effects bench/bench_effects; then
  row eff_BM_PartsimWorld/100000 "bench_effects: \`BM_PartsimWorld/100000\` (median of $EFFECTS_REPS repetitions a process)" "%.1f µs/step"
  row eff_BM_PartsimWorldBesideUnusedEffects/100000 "bench_effects: \`BM_PartsimWorldBesideUnusedEffects/100000\` (median of $EFFECTS_REPS repetitions a process)" "%.1f µs/step"
  row effcpu_BM_PartsimWorld/100000 "bench_effects: \`BM_PartsimWorld/100000\`, its CPU time" "%.1f µs/step"
  row effcpu_BM_PartsimWorldBesideUnusedEffects/100000 "bench_effects: \`BM_PartsimWorldBesideUnusedEffects/100000\`, its CPU time" "%.1f µs/step"
  rounds effects @/bench/bench_effects --benchmark_filter=^BM_PartsimWorld \
    --benchmark_repetitions=$EFFECTS_REPS --benchmark_report_aggregates_only=true --benchmark_format=console
  failed_note effects bench_effects
elif ! want effects; then
  skipped "bench_effects"
fi

# --- the table -----------------------------------------------------------------------------------
describe() {  # describe BUILD_DIR: "dir (source SRC, commit X[, uncommitted changes], BUILD_TYPE)"
  local d=$1 src="" rev="" type="" extra=""
  if [ -f "$d/CMakeCache.txt" ]; then
    src=$(sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' "$d/CMakeCache.txt" | head -1)
    type=$(sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' "$d/CMakeCache.txt" | head -1)
  fi
  if [ -n "$src" ] && rev=$(git -C "$src" rev-parse --short HEAD 2>/dev/null); then
    extra="source \`$src\`, commit \`$rev\`"
    [ -n "$(git -C "$src" status --porcelain --untracked-files=no 2>/dev/null)" ] &&
      extra+=" (the worktree has uncommitted changes)"
  elif [ -n "$src" ]; then
    extra="source \`$src\`, commit not determinable"
  else
    extra="source not determinable (no CMakeCache.txt)"
  fi
  [ -x "$d/partsim" ] && extra+=", \`partsim\` built $(date -u -r "$d/partsim" '+%Y-%m-%d %H:%M UTC')"
  echo "\`$d\` — $extra, build type ${type:-unknown}"
}
ELAPSED=$(( $(date +%s) - T_START ))
{
  echo "# partsim benchmarks: old build against new"
  echo
  echo "$(date -u '+%Y-%m-%d %H:%M UTC'), $(getconf _NPROCESSORS_ONLN) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)), load average at start: $LOAD_START (at end: $(cut -d' ' -f1-3 /proc/loadavg)). Single-threaded (OMP_NUM_THREADS=1 PARTSIM_THREADS=1); old and new interleaved, medians of $REPS round(s)$([ $QUICK = 1 ] && echo ', --quick (fewer steps; a smoke run)'); $((ELAPSED / 60)) min $((ELAPSED % 60)) s in all."
  echo
  echo "- old: $(describe "$OLD")"
  echo "- new: $(describe "$NEW")"
  echo
  CHANGED=$(diff <(echo "$STAMPS_START") <(stamps) | sed -n 's/^> \(.*\) [0-9]*$/\1/p' | xargs)
  [ -n "$CHANGED" ] && echo "**Rebuilt during this run (the numbers may mix two builds):** \`$CHANGED\`" && echo
  echo "| workload | old | new | new/old | within 3 % |"
  echo "|---|---|---|---|---|"
  awk -F'\t' '
    function median(key, side,   n, a, i, j, t) {
      n = cnt[key, side]
      for (i = 1; i <= n; ++i) a[i] = v[key, side, i]
      for (i = 2; i <= n; ++i) for (j = i; j > 1 && a[j - 1] > a[j]; --j) { t = a[j]; a[j] = a[j - 1]; a[j - 1] = t }
      return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
    }
    FILENAME == ARGV[1] { k = $1 SUBSEP $2; v[$1, $2, ++cnt[k]] = $3 + 0; next }
    $1 == "note" { printf "| %s | — | — | — | %s |\n", $2, $3; next }
    {
      key = $2; fmt = $4
      if (!cnt[key, "old"] || !cnt[key, "new"]) {
        printf "| %s | %s | %s | — | not measured (no value parsed from %s) |\n", $3,
          cnt[key, "old"] ? sprintf(fmt, median(key, "old")) : "—",
          cnt[key, "new"] ? sprintf(fmt, median(key, "new")) : "—",
          !cnt[key, "old"] && !cnt[key, "new"] ? "either side" : !cnt[key, "old"] ? "old" : "new"
        next
      }
      o = median(key, "old"); n = median(key, "new")
      if (o <= 0) { printf "| %s | " fmt " | " fmt " | — | — (old is 0) |\n", $3, o, n; next }
      r = n / o
      printf "| %s | " fmt " | " fmt " | %.3f (%+.1f %%) | %s |\n", $3, o, n, r, 100 * (r - 1),
        r <= 1.03 ? "yes" : "**no**"
    }' "$WORK/vals" "$WORK/order"
  if [ -s "$WORK/sim_rss.old" ] && [ -s "$WORK/sim_rss.new" ]; then
    echo
    mb() { sort -g "$1" | awk '{a[NR] = $1} END {printf "%.0f MB", (NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2) / 1024}'; }
    echo "Peak RSS of the 1M \`partsim simulate\` run (median): old $(mb "$WORK/sim_rss.old"), new $(mb "$WORK/sim_rss.new")."
    EO=$(cat "$WORK/sim_energy.old") EN=$(cat "$WORK/sim_energy.new")
    echo "Energy at its end — old: \`$EO\`; new: \`$EN\` ($([ "$EO" = "$EN" ] && echo the same || echo '**they differ**'))."
  fi
  echo
  echo "All values are times (lower is better); within 3 % = new/old ≤ 1.03. Raw output: \`$RAW/\`."
} > "$OUT/compare.md"
cat "$OUT/compare.md"
say "wrote $OUT/compare.md ($((ELAPSED / 60)) min $((ELAPSED % 60)) s)"
