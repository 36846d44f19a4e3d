#!/usr/bin/env bash
# bench-render.sh — the rendering, PNG and pipeline rows of the benchmark suite (issue #6).
# Builds build-bench/ (Release, PARTSIM_BENCH=ON) if needed, runs every row with its baseline
# interleaved in the same run, and prints Markdown tables: medians, ratios, goal met or not.
# Measured, never pass/fail: the exit status says only whether the benchmarks ran.
#
# Usage: scripts/bench-render.sh [--quick]
#   --quick   a 3 s fountain and fewer repetitions (a smoke run, not for reporting)
# Environment: BENCH_REPS (rounds, default 5; 2 with --quick), BENCH_BUILD (default build-bench),
#   BENCH_ONLY (a space-separated subset of: render png pipeline; default all three)
#
# Rows (exact workloads):
#  1. render + read-back, 100k particles (bench/render_workload.h), 1280x720, 4x MSAA, per
#     frame: partsim's Renderer (bench_render) against bench/osmesa_floor.cpp, the minimal
#     OSMesa program drawing the same point sprites with the same shaders. Goal <= 1.25x.
#     Sweeps: 10k/100k/1M particles at 1280x720, and 640x360/1280x720/1920x1080 at 100k.
#  2. PNG encode of a rendered 1280x720 frame (scenes/fountain.toml at t = 5 s, bench_png):
#     partsim's encodePng against stb_image_write's defaults. Goal <= 15 ms.
#  3. the full 10 s fountain (301 frames, 1280x720) to PNG + MP4: wall time of
#     `partsim render scenes/fountain.toml` against the sum of its stages run one after
#     another, each alone: (a) `PARTSIM_RENDER_OVERLAP=0 partsim render --no-png --no-video`
#     (simulation, rendering and read-back, serial on the main thread: each frame read back
#     right after it is submitted), (b) bench_stages png: the same 301 frames (read into
#     memory first, untimed) through PngSink as the pipeline configures it (2 workers), (c)
#     bench_stages video: the same frames through VideoSink (libx264 veryfast CRF 20). Also (a)
#     with the overlap (simulating frame k+1 while llvmpipe rasterises frame k), the full run's
#     CPU use (user + system over wall, of all cores), and `render --no-png` (MP4 only).
#     Goals (issue 18; the earlier full <= 0.6 x (a + b + c) is retired): the full run under
#     10 s, faster than its video plays, and the MP4-only run under 5 s.
#  4. x264 presets: bench_stages video at ultrafast / veryfast / medium, CRF 20, 1280x720.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
BUILD="${BENCH_BUILD:-build-bench}"
QUICK=0
[ "${1:-}" = "--quick" ] && QUICK=1
REPS="${BENCH_REPS:-$([ $QUICK = 1 ] && echo 2 || echo 5)}"
DURATION_ARGS=()
[ $QUICK = 1 ] && DURATION_ARGS=(--duration 3)

BIN="$BUILD/bench"
if [ ! -x "$BIN/bench_render" ] || [ ! -x "$BIN/bench_png" ] || [ ! -x "$BIN/bench_stages" ] ||
   [ ! -x "$BIN/osmesa_floor" ] || [ ! -x "$BUILD/partsim" ]; then
  echo "bench-render: building $BUILD (Release, PARTSIM_BENCH=ON)" >&2
  cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DPARTSIM_BENCH=ON >/dev/null
fi
# Always (cheap when up to date): never benchmark a stale binary.
cmake --build "$BUILD" -j"$(getconf _NPROCESSORS_ONLN)" --target partsim bench_render bench_png bench_stages \
  osmesa_floor >/dev/null
PARTSIM="$BUILD/partsim"

TMP="$(mktemp -d "${TMPDIR:-/tmp}/bench-render.XXXXXX")"
trap 'rm -rf "$TMP"' EXIT

want() { [[ " ${BENCH_ONLY:-render png pipeline} " == *" $1 "* ]]; }
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {
  if (NR == 0) print "nan"; else if (NR % 2) print a[(NR+1)/2]; else print (a[NR/2]+a[NR/2+1])/2 }'; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", a / b }'; }
fmt() { awk -v a="$1" -v d="${2:-1}" 'BEGIN { printf "%.*f", d, a }'; }
goal() { awk -v v="$1" -v g="$2" 'BEGIN { print (v <= g) ? "yes" : "no" }'; }
now() { date +%s.%N; }
field() { tr ' ' '\n' | sed -n "s/^$1=//p"; }  # "k=v k2=v2" lines -> the value of key $1

echo "bench-render: $(getconf _NPROCESSORS_ONLN) cores, load $(cut -d' ' -f1-3 /proc/loadavg), $REPS rounds" >&2

# ---- 1. render + read-back ------------------------------------------------------------------
if want render; then
CONFIGS=("100000 1280 720" "10000 1280 720" "1000000 1280 720" "100000 640 360"
         "100000 1920 1080")
declare -A FLOOR PART READ
for cfg in "${CONFIGS[@]}"; do FLOOR[$cfg]=""; PART[$cfg]=""; READ[$cfg]=""; done
for ((r = 0; r < REPS; ++r)); do
  for cfg in "${CONFIGS[@]}"; do
    read -r n w h <<<"$cfg"
    frames=10
    [ "$n" -ge 1000000 ] && frames=4
    f=$("$BIN/osmesa_floor" "$n" "$w" "$h" "$frames" | field median_ms)
    csv=$("$BIN/bench_render" --benchmark_format=csv \
      --benchmark_filter="BM_RenderReadback/particles:$n/w:$w/h:$h/" 2>/dev/null)
    line=$(grep '^"BM_RenderReadback' <<<"$csv" | head -1)
    p=$(cut -d, -f3 <<<"$line")
    # counters follow the fixed columns: particles, readback_ms, render_ms (alphabetical)
    hdr=$(grep '^name,' <<<"$csv")
    col=$(tr ',' '\n' <<<"$hdr" | grep -n '^"\?readback_ms"\?$' | cut -d: -f1)
    rb=$(cut -d, -f"$col" <<<"$line")
    FLOOR[$cfg]+="$f "; PART[$cfg]+="$p "; READ[$cfg]+="$rb "
  done
done

echo
echo "### Render + read-back per frame (4x MSAA, particles only; medians of $REPS rounds)"
echo
echo "| workload | osmesa_floor | partsim | of which read-back | ratio | goal |"
echo "|---|---|---|---|---|---|"
for cfg in "${CONFIGS[@]}"; do
  read -r n w h <<<"$cfg"
  # shellcheck disable=SC2086
  mf=$(median ${FLOOR[$cfg]}); mp=$(median ${PART[$cfg]}); mr=$(median ${READ[$cfg]})
  g="—"
  [ "$cfg" = "100000 1280 720" ] && g="<= 1.25x: $(goal "$(ratio "$mp" "$mf")" 1.25)"
  echo "| $n particles, ${w}x${h} | $(fmt "$mf") ms | $(fmt "$mp") ms | $(fmt "$mr") ms |" \
       "$(ratio "$mp" "$mf")x | $g |"
done

fi

# ---- 2. PNG ---------------------------------------------------------------------------------
if want png; then
csv=$("$BIN/bench_png" --benchmark_format=csv --benchmark_repetitions="$REPS" \
  --benchmark_report_aggregates_only=true 2>/dev/null)
kcol=$(grep '^name,' <<<"$csv" | tr ',' '\n' | grep -n '^"\?kib"\?$' | cut -d: -f1)
png_row() {  # name label
  local l; l=$(grep "^\"$1_median\"" <<<"$csv" | head -1)
  echo "| $2 | $(fmt "$(cut -d, -f3 <<<"$l")") ms | $(fmt "$(cut -d, -f4 <<<"$l")") ms |" \
       "$(fmt "$(cut -d, -f"$kcol" <<<"$l")" 0) KiB |"
}
stb=$(grep '^"BM_StbDefaults/real_time_median"' <<<"$csv" | cut -d, -f4)
ours=$(grep '^"BM_Partsim/real_time_median"' <<<"$csv" | cut -d, -f4)
ours_wall=$(grep '^"BM_Partsim/real_time_median"' <<<"$csv" | cut -d, -f3)
echo
echo "### PNG encode, fountain frame at t = 5 s, 1280x720 (medians of $REPS repetitions)"
echo
echo "| writer | wall | CPU | size |"
echo "|---|---|---|---|"
png_row BM_StbDefaults/real_time "stb_image_write defaults"
png_row BM_Partsim/real_time "partsim encodePng (no filter, libdeflate 1)"
for f in 0 1 2 4 5; do
  for lv in 0 1 2 3 4 6; do
    grep -q "^\"BM_Settings/filter:$f/level:$lv/real_time_median\"" <<<"$csv" || continue
    png_row "BM_Settings/filter:$f/level:$lv/real_time" "filter $f, libdeflate level $lv"
  done
done
echo
echo "partsim vs stb defaults (CPU): $(ratio "$ours" "$stb")x;" \
     "goal <= 15 ms: CPU $(fmt "$ours") ms -> $(goal "$ours" 15)," \
     "wall $(fmt "$ours_wall") ms -> $(goal "$ours_wall" 15)"

fi

# ---- 3. pipeline, and 4. x264 presets -------------------------------------------------------
if want pipeline; then
# A partsim run's wall and CPU (user + system, all threads) seconds: "wall cpu".
timed_run() {
  local TIMEFORMAT='%R %U %S' t
  t=$({ time "$@" >"$TMP/run.txt" 2>"$TMP/run.err"; } 2>&1)
  awk '{ printf "%s %s\n", $1, $2 + $3 }' <<<"$t"
}
MP4=(); CMP4=(); FULL=(); SERIAL=(); OVL=(); PNGS=(); VIDS=(); RATIOS=(); CFULL=(); CSER=(); COVL=(); CPNG=(); CVID=()
declare -A PRESET_FPS PRESET_KIB PRESET_PSNR
PRESETS=(ultrafast veryfast medium)
for p in "${PRESETS[@]}"; do PRESET_FPS[$p]=""; PRESET_KIB[$p]=""; PRESET_PSNR[$p]=""; done
for ((r = 0; r < REPS; ++r)); do
  rm -rf "$TMP/full"
  read -r full cfull < <(timed_run "$PARTSIM" render scenes/fountain.toml "${DURATION_ARGS[@]}" \
    -o "$TMP/full" -q)
  cp "$TMP/run.txt" "$TMP/full.txt"
  read -r ser cser < <(timed_run env PARTSIM_RENDER_OVERLAP=0 "$PARTSIM" render \
    scenes/fountain.toml "${DURATION_ARGS[@]}" --no-png --no-video -q)
  read -r ovl covl < <(timed_run "$PARTSIM" render scenes/fountain.toml "${DURATION_ARGS[@]}" \
    --no-png --no-video -q)
  rm -rf "$TMP/mp4"
  read -r mp4 cmp4 < <(timed_run "$PARTSIM" render scenes/fountain.toml "${DURATION_ARGS[@]}" \
    -o "$TMP/mp4" --no-png -q)
  out=$("$BIN/bench_stages" png "$TMP/full" 2)
  png=$(field seconds <<<"$out"); cpng=$(field cpu <<<"$out")
  out=$("$BIN/bench_stages" video "$TMP/full" veryfast 20)
  vid=$(field seconds <<<"$out"); cvid=$(field cpu <<<"$out")
  MP4+=("$mp4"); CMP4+=("$cmp4"); FULL+=("$full"); SERIAL+=("$ser"); OVL+=("$ovl"); PNGS+=("$png"); VIDS+=("$vid")
  CFULL+=("$cfull"); CSER+=("$cser"); COVL+=("$covl"); CPNG+=("$cpng"); CVID+=("$cvid")
  RATIOS+=("$(awk -v f="$full" -v s="$ser" -v p="$png" -v v="$vid" 'BEGIN { print f/(s+p+v) }')")
  for p in "${PRESETS[@]}"; do
    out=$("$BIN/bench_stages" video "$TMP/full" "$p" 20)
    PRESET_FPS[$p]+="$(field fps <<<"$out") "; PRESET_KIB[$p]+="$(field kib <<<"$out") "
    PRESET_PSNR[$p]+="$(field psnr <<<"$out") "
  done
done
frames=$(find "$TMP/full" -name 'frame_*.png' | wc -l)
mf=$(median "${FULL[@]}"); ms=$(median "${SERIAL[@]}"); mpng=$(median "${PNGS[@]}")
mv=$(median "${VIDS[@]}"); mr=$(median "${RATIOS[@]}")
mo=$(median "${OVL[@]}"); co=$(median "${COVL[@]}")
mm=$(median "${MP4[@]}"); cm=$(median "${CMP4[@]}")
cf=$(median "${CFULL[@]}"); cs=$(median "${CSER[@]}"); cp=$(median "${CPNG[@]}")
cv=$(median "${CVID[@]}")
sum=$(awk -v s="$ms" -v p="$mpng" -v v="$mv" 'BEGIN { print s + p + v }')
csum=$(awk -v s="$cs" -v p="$cp" -v v="$cv" 'BEGIN { print s + p + v }')
echo
echo "### Pipeline: fountain ($frames frames, 1280x720) to PNG + MP4 (medians of $REPS rounds)"
echo
echo "| measurement | wall s | CPU s |"
echo "|---|---|---|"
echo "| (a) simulate + render + read-back alone, serial (\`PARTSIM_RENDER_OVERLAP=0 render --no-png --no-video\`) |" \
     "$(fmt "$ms" 2) | $(fmt "$cs" 2) |"
echo "| (b) PNG stage alone (PngSink, 2 workers) | $(fmt "$mpng" 2) | $(fmt "$cp" 2) |"
echo "| (c) encode stage alone (VideoSink, x264 veryfast CRF 20) | $(fmt "$mv" 2) |" \
     "$(fmt "$cv" 2) |"
echo "| sum of stages (a + b + c) | $(fmt "$sum" 2) | $(fmt "$csum" 2) |"
echo "| full run (\`partsim render\`, PNG + MP4, overlapped) | $(fmt "$mf" 2) | $(fmt "$cf" 2) |"
echo "| (a) with the overlap (simulation of frame k+1 while frame k is rasterised) |" \
     "$(fmt "$mo" 2) | $(fmt "$co" 2) |"
echo "| MP4 only (\`partsim render --no-png\`) | $(fmt "$mm" 2) | $(fmt "$cm" 2) |"
echo
if [ $QUICK = 0 ]; then  # issue 18: faster than the 10 s video plays
  echo "Real time (issue 18): full run $(fmt "$mf" 2) s, goal < 10 s: $(goal "$mf" 9.999);" \
       "MP4 only $(fmt "$mm" 2) s, goal < 5 s: $(goal "$mm" 4.999)."
fi
echo "full / sum: $(ratio "$mf" "$sum") (median of per-round ratios $(fmt "$mr" 2))."
echo "No overlap can beat the main thread's chain: (a) / sum = $(ratio "$ms" "$sum") serial," \
     "$(ratio "$mo" "$sum") with the overlap." \
     "CPU: the full run used $(fmt "$cf" 2) s against $(fmt "$csum" 2) s for the stages alone," \
     "$(awk -v c="$cf" -v w="$mf" 'BEGIN { printf "%.2f", c / w }') cores on average," \
     "$(awk -v c="$cf" -v w="$mf" -v n="$(getconf _NPROCESSORS_ONLN)" 'BEGIN { printf "%.0f", 100 * c / w / n }') %" \
     "of the $(getconf _NPROCESSORS_ONLN) (load $(cut -d' ' -f1-3 /proc/loadavg))." \
     "CPU bound with all $(getconf _NPROCESSORS_ONLN) cores free: full >= CPU / cores = $(awk -v c="$cf" -v n="$(getconf _NPROCESSORS_ONLN)" 'BEGIN { printf "%.2f", c / n }') s," \
     "$(awk -v c="$cf" -v n="$(getconf _NPROCESSORS_ONLN)" -v s="$sum" 'BEGIN { printf "%.2f", c / n / s }') of the sum."
echo
echo "Last full run's summary:"
echo
echo '```'
sed -n '1,11p' "$TMP/full.txt"
echo '```'
echo
echo "### x264 presets, the same $frames frames, 1280x720, CRF 20 (medians of $REPS rounds)"
echo
echo "| preset | fps (VideoSink: RGBA -> yuv420p + x264 + mux) | MP4 size | PSNR, middle frame |"
echo "|---|---|---|---|"
for p in "${PRESETS[@]}"; do
  # shellcheck disable=SC2086
  echo "| $p | $(fmt "$(median ${PRESET_FPS[$p]})") | $(fmt "$(median ${PRESET_KIB[$p]})" 0) KiB |" \
       "$(fmt "$(median ${PRESET_PSNR[$p]})" 2) dB |"
done
fi
