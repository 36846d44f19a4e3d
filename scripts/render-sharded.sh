#!/usr/bin/env bash
# render-sharded.sh — render a scene in several processes on one machine: simulate once into a
# frame cache, render frame ranges from it in parallel, then assemble the MP4. The PNG frames
# and the MP4 are the same bytes as one `partsim render SCENE` writes (tests/test_shards.cpp).
#
#   scripts/render-sharded.sh SCENE.toml [-j SHARDS] [-o DIR] [--cache DIR] [-- FLAGS...]
#
#   -j SHARDS    processes (default: the number of cores)
#   -o DIR       output folder (default: output/<scene name>)
#   --cache DIR  frame cache (default: DIR/../.<scene name>.cache, kept afterwards)
#   FLAGS        scene overrides given to every step, e.g. -- --size 640x360 --duration 2
#
# Shards run under GNU parallel when it is installed (Debian package `parallel`), else as
# plain background jobs; PARTSIM_SHARD_RUNNER=background forces the latter. The partsim
# binary is $PARTSIM, else build/partsim beside this script, else `partsim` on the PATH.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
partsim=${PARTSIM:-}
if [[ -z $partsim ]]; then
  if [[ -x $here/../build/partsim ]]; then partsim=$here/../build/partsim; else partsim=partsim; fi
fi

usage() { sed -n '4,10p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[[ $# -ge 1 ]] || usage
scene=$1; shift
shards=$(nproc 2>/dev/null || echo 2)
out="" cache=""
while [[ $# -gt 0 ]]; do
  case $1 in
    -j) shards=$2; shift 2 ;;
    -o) out=$2; shift 2 ;;
    --cache) cache=$2; shift 2 ;;
    --) shift; break ;;
    *) usage ;;
  esac
done
flags=("$@")
[[ $shards =~ ^[1-9][0-9]*$ ]] || { echo "render-sharded.sh: -j: expected a number, got '$shards'" >&2; exit 2; }

# assemble takes --fps and --duration of the flags (the frame count and rate it checks).
assemble_flags=()
for ((i = 0; i < ${#flags[@]}; ++i)); do
  case ${flags[i]} in
    --fps | --duration) assemble_flags+=("${flags[i]}" "${flags[i + 1]}"); ((++i)) ;;
    --fps=* | --duration=*) assemble_flags+=("${flags[i]}") ;;
  esac
done

t0=$(date +%s%N)
if [[ -z $out ]]; then  # render's default: output/<scene name>
  name=$("$partsim" check "$scene" "${flags[@]}" | sed -n 's/^.*: valid scene "\(.*\)"$/\1/p')
  out=output/$name
fi
[[ -n $cache ]] || cache=$(dirname "$out")/.$(basename "$out").cache
"$partsim" simulate "$scene" --cache "$cache" --quiet "${flags[@]}" > /dev/null

# Shard i of N draws frames floor(i·F/N) .. floor((i+1)·F/N) - 1 (partsim render --shard).
shard_ids=()
for ((i = 0; i < shards; ++i)); do shard_ids+=("$i/$shards"); done
echo "render-sharded.sh: $shards shards, --shard 0/$shards to $((shards - 1))/$shards"

render=("$partsim" render "$scene" --from-cache "$cache" -o "$out" --quiet "${flags[@]}" --shard)
# (each shard prints its summary; its "shard" line names its frames)
if [[ ${PARTSIM_SHARD_RUNNER:-} != background ]] && command -v parallel > /dev/null; then
  parallel --will-cite -q --halt now,fail=1 "${render[@]}" {} ::: "${shard_ids[@]}"
else
  pids=()
  for r in "${shard_ids[@]}"; do
    "${render[@]}" "$r" &
    pids+=($!)
  done
  status=0
  for p in "${pids[@]}"; do wait "$p" || { s=$?; ((status == 0)) && status=$s; }; done
  ((status == 0)) || { echo "render-sharded.sh: a shard failed (exit $status)" >&2; exit "$status"; }
fi

"$partsim" assemble "$out" --scene "$scene" --quiet "${assemble_flags[@]}"
ms=$((($(date +%s%N) - t0) / 1000000))
printf 'render-sharded.sh: %s in %d.%03d s\n' "$out" $((ms / 1000)) $((ms % 1000))
