#!/usr/bin/env bash
# run.sh — partsim on a real, one-node Slurm cluster (Debian's slurm-wlm and munge, daemons
# started here by tests/slurm/cluster.sh and stopped by PID at the end). Run by .ci/run as root;
# skipped with a message otherwise (installing packages and starting daemons needs root).
#
#   tests/slurm/run.sh [BUILD_DIR]     (default: build/; BUILD_DIR/partsim is tested)
#
# It asserts, against a plain `partsim render` of a small scene on all cores (md5 of every PNG
# and of the MP4):
#   1. scripts/slurm-submit.sh --shards 4 (simulate -> 4 shards bound to one CPU each ->
#      assemble bound to one CPU) writes the same PNG frames and the same MP4;
#   2. a shard cancelled with scancel cancels the assemble (not left pending); re-submitted
#      alone (slurm-submit.sh --missing: that shard only, --shard slurm/4) it renders only its
#      frames, and the result is the same again;
#   3. a stepped array (--array=0-6:2, --shard slurm) draws every frame exactly once;
#   4. a corrupt cache frame fails its shard with the checksum message, and the assemble is
#      cancelled, not left pending.
# KEEP=1 keeps the work folder (logs of the daemons and jobs) for a look afterwards.
set -euo pipefail

src=$(cd "$(dirname "$0")/../.." && pwd)
build=$(realpath "${1:-$src/build}")
if [[ $(id -u) -ne 0 ]]; then
  echo "slurm test: skipped (needs root: installs slurm-wlm and munge, starts their daemons)"
  exit 0
fi
[[ -x $build/partsim ]] || { echo "slurm test: $build/partsim not built" >&2; exit 1; }
t0=$(date +%s)
"$src/scripts/install-deps.sh" --slurm

export PARTSIM=$build/partsim
work=$(mktemp -d /tmp/partsim-slurm.XXXXXX)
source "$src/tests/slurm/cluster.sh"
finish() {
  cluster_stop
  if [[ ${KEEP:-0} == 1 ]]; then echo "slurm test: kept $work"; else rm -rf "$work"; fi
}
trap finish EXIT
cluster_start "$work/cluster"
echo "slurm test: cluster up ($(sinfo -h -o '%N, %c CPUs, %T') in $(($(date +%s) - t0)) s)"

failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
pass() { echo "ok:   $*"; }

scene=$src/scenes/springs.toml
flags=(--size 160x90 --duration 1)  # 31 frames, trails: every frame needs the history
submit=("$src/scripts/slurm-submit.sh" "$scene" --shards 4)

# Waits until none of the jobs is pending or running (at most 180 s).
wait_jobs() {
  local ids
  ids=$(echo "$@" | tr ' ' ,)
  for _ in $(seq 360); do
    [[ -z $(squeue -h -j "$ids" 2> /dev/null) ]] && return 0
    sleep 0.5
  done
  fail "jobs $ids still queued after 180 s"
  squeue
}
job_field() {  # job_field ID KEY: the KEY=value of `scontrol show job ID`, one line per task
  scontrol -o show job "$1" | grep -o " $2=[^ ]*" | cut -d= -f2
}
job_id() {  # job_id STAGE OUTPUT: the id slurm-submit.sh printed for the stage
  sed -n "s/^jobs: .*$1=\([0-9a-z]*\).*/\1/p" <<< "$2"
}
md5_frames() { (cd "$1" && md5sum frame_*.png | md5sum | cut -d' ' -f1); }
md5_file() { md5sum "$1" | cut -d' ' -f1; }
# same_as_plain WHAT DIR: DIR's 31 PNG frames and MP4 have the plain render's bytes.
same_as_plain() {
  local n frames mp4
  n=$(find "$2" -maxdepth 1 -name 'frame_*.png' | wc -l)
  frames=$(md5_frames "$2")
  mp4=$(md5_file "$2/springs.mp4" 2> /dev/null || echo none)
  echo "      $1: $n PNG frames, md5 of their md5s $frames, MP4 md5 $mp4"
  [[ $n == 31 && $frames == "$plain_frames" ]] && pass "$1: PNG frames identical" ||
    fail "$1: PNG frames differ from the plain render"
  [[ $mp4 == "$plain_mp4" ]] && pass "$1: MP4 identical" || fail "$1: MP4 differs"
}

# The reference: one plain render, on all cores, outside Slurm.
"$PARTSIM" render "$scene" "${flags[@]}" -o "$work/plain" --quiet > /dev/null
plain_frames=$(md5_frames "$work/plain")
plain_mp4=$(md5_file "$work/plain/springs.mp4")
echo "      plain render: 31 PNG frames, md5 of their md5s $plain_frames, MP4 md5 $plain_mp4"

# 1. The three stages through the submit script.
t=$(date +%s)
out=$("${submit[@]}" -o "$work/one" --cache "$work/one.cache" "${flags[@]}")
echo "$out" | sed 's/^/      | /'
asm=$(job_id assemble "$out")
wait_jobs "$(job_id simulate "$out")" "$(job_id render "$out")" "$asm"
[[ $(job_field "$asm" JobState) == COMPLETED ]] || fail "1: assemble job $asm: $(job_field "$asm" JobState)"
grep -q "threads=3 lookahead_threads=1 sliced_threads=0" "$work/one/logs/assemble-$asm.log" ||
  fail "1: the assemble log does not name the x264 threads"
same_as_plain "1. submit script, 4 shards" "$work/one"
echo "      (stage 1 in $(($(date +%s) - t)) s)"

# 2. Shard 2 cancelled while it waits for the simulation; then re-submitted alone.
t=$(date +%s)
out=$("${submit[@]}" -o "$work/two" --cache "$work/two.cache" "${flags[@]}")
arr=$(job_id render "$out") asm=$(job_id assemble "$out")
scancel "${arr}_2"
wait_jobs "$(job_id simulate "$out")" "$arr" "$asm"
state=$(job_field "$asm" JobState) reason=$(job_field "$asm" Reason)
[[ $state == CANCELLED ]] && pass "2: shard 2 cancelled -> assemble $state ($reason)" ||
  fail "2: shard 2 cancelled, assemble is $state ($reason)"
out=$("${submit[@]}" -o "$work/two" --cache "$work/two.cache" --missing "${flags[@]}")
echo "$out" | sed 's/^/      | /'
arr=$(job_id render "$out") asm=$(job_id assemble "$out")
[[ $(job_id simulate "$out") == none ]] || fail "2: --missing simulated again"
grep -q "render    job $arr, array 2 " <<< "$out" || fail "2: --missing did not submit shard 2 alone"
wait_jobs "$arr" "$asm"
log=$work/two/logs/render-${arr}_2.log
grep -q "shard      2 of 4: frames 15..22 of 31" "$log" && grep -q "(8 PNG frames 15..22)" "$log" &&
  pass "2: the re-submitted shard drew frames 15..22 only" || fail "2: $log: $(cat "$log")"
same_as_plain "2. after the re-submitted shard" "$work/two"
echo "      (stage 2 in $(($(date +%s) - t)) s)"

# 3. A stepped array, --array=0-6:2 (task ids 0, 2, 4, 6), from the cache of 1.
t=$(date +%s)
step=$(sbatch --parsable --array=0-6:2 --output="$work/step-%a.log" --wrap \
  "echo cpus=\$(nproc); exec $PARTSIM render --from-cache $work/one.cache --shard slurm -o $work/step --quiet")
wait_jobs "$step"
drawn=$(cat "$work"/step-*.log | sed -n 's/.*(\([0-9]*\) PNG frames \([0-9]*\)\.\.\([0-9]*\))/\2 \3/p' |
  sort -n | awk '{for (k = $1; k <= $2; ++k) print k}')
if [[ $drawn == "$(seq 0 30)" ]]; then
  pass "3: --array=0-6:2 drew every frame exactly once: $(sed -n 's/^  shard *\([0-9]* of 4: frames [0-9.]*\) .*(\(SLURM_ARRAY_TASK_ID=[0-9]*\) .*/\1 (\2)/p' "$work"/step-*.log | paste -sd ';')"
else
  fail "3: --array=0-6:2 drew frames: $(echo $drawn)"
fi
cpus=$(cat "$work"/step-*.log | sed -n 's/^cpus=//p' | sort -u | tr '\n' ' ')
[[ $cpus == "1 " ]] && pass "3: each task saw 1 CPU (task/affinity binding)" || fail "3: tasks saw $cpus CPUs"
"$PARTSIM" assemble "$work/step" --cache "$work/one.cache" --quiet > /dev/null
same_as_plain "3. stepped array" "$work/step"
echo "      (stage 3 in $(($(date +%s) - t)) s)"

# 4. A corrupt frame in the cache: its shard fails naming it, the assemble is cancelled.
t=$(date +%s)
cp -r "$work/one.cache" "$work/bad.cache"
python3 - "$work/bad.cache/frame_00020.state" << 'EOF'
import sys
path = sys.argv[1]
data = bytearray(open(path, "rb").read())
data[len(data) // 2] ^= 0x10
open(path, "wb").write(data)
EOF
out=$("${submit[@]}" -o "$work/bad" --cache "$work/bad.cache" --missing "${flags[@]}")
arr=$(job_id render "$out") asm=$(job_id assemble "$out")
wait_jobs "$arr" "$asm"
log=$work/bad/logs/render-${arr}_2.log
grep -q "frame_00020.state: payload checksum mismatch" "$log" &&
  pass "4: shard 2 failed: $(cat "$log")" || fail "4: $log: $(cat "$log")"
tasks=$(scontrol -o show job "$arr" | grep -o 'ArrayTaskId=[0-9]* .*JobState=[A-Z]*' |
  sed 's/ArrayTaskId=\([0-9]*\) .*JobState=/\1:/' | sort | tr '\n' ' ')
[[ $tasks == "0:COMPLETED 1:COMPLETED 2:FAILED 3:COMPLETED " ]] || fail "4: shard states $tasks"
state=$(job_field "$asm" JobState) reason=$(job_field "$asm" Reason)
[[ $state == CANCELLED ]] && pass "4: assemble $state ($reason), not left pending" ||
  fail "4: assemble is $state ($reason)"
echo "      (stage 4 in $(($(date +%s) - t)) s)"

echo "slurm test: $failures failures, $(($(date +%s) - t0)) s in all"
((failures == 0))
