#!/usr/bin/env bash
# slurm-submit.sh — render a scene on a Slurm cluster as three jobs: simulate into a frame
# cache, an array of N render shards (task I draws shard I of N: partsim render --shard
# slurm/N), then assemble the MP4. Each stage starts only when the one before succeeded; when
# one fails, the stages after it are cancelled (--kill-on-invalid-dep=yes), not left pending.
#
#   scripts/slurm-submit.sh SCENE.toml --shards N [-o DIR] [--cache DIR] [--cpus C]
#                           [--sim-cpus C] [--missing] [FLAGS...] [-- SBATCH_OPTIONS...]
#
#   --shards N      render shards: array tasks 0 to N-1 (make each a few minutes of work:
#                   Slurm spends seconds starting every job)
#   -o DIR          output folder (default: output/<scene name>)
#   --cache DIR     frame cache (default: DIR/../.<scene name>.cache)
#   --cpus C        CPUs per render shard (default 1); llvmpipe draws with as many threads
#                   (LP_NUM_THREADS) as the task was given CPUs
#   --sim-cpus C    CPUs of the simulate job (default 1; PARTSIM_THREADS follows)
#   --missing       no simulation (the cache exists): submit only the shards whose frames are
#                   missing from DIR, then the assemble — how failed shards are re-submitted
#   FLAGS           given to simulate, e.g. --size 1920x1080 --duration 4; the render shards
#                   and the assemble take them from the cache
#   SBATCH_OPTIONS  added to every sbatch, e.g. -- --partition=short --time=30
#
# Prints the job ids (and a line "jobs: simulate=ID render=ID assemble=ID" for scripts) and
# the command that re-submits the failed shards. Logs: DIR/logs/simulate-JOB.log,
# render-JOB_TASK.log, assemble-JOB.log. The partsim binary is $PARTSIM, else `partsim` on
# the PATH, else build/partsim beside this script; it, the scene file and both folders must be
# on a file system every node sees, at the same paths.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
usage() { sed -n '7,20p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
die() { echo "slurm-submit.sh: $*" >&2; exit 2; }

partsim=${PARTSIM:-$(command -v partsim || true)}
[[ -n $partsim ]] || partsim=$here/../build/partsim
[[ -x $partsim ]] || die "no partsim binary (set PARTSIM, or put partsim on the PATH)"
partsim=$(realpath "$partsim")
command -v sbatch > /dev/null || die "sbatch not found: run this on a Slurm login node"

[[ $# -ge 1 && $1 != -* ]] || usage
scene=$(realpath "$1") || die "$1: no such scene file"
shift
shards="" out="" cache="" cpus=1 sim_cpus=1 missing=0 flags=() sbatch_opts=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --shards) shards=${2-}; shift 2 ;;
    -o) out=${2-}; shift 2 ;;
    --cache) cache=${2-}; shift 2 ;;
    --cpus) cpus=${2-}; shift 2 ;;
    --sim-cpus) sim_cpus=${2-}; shift 2 ;;
    --missing) missing=1; shift ;;
    --) shift; sbatch_opts=("$@"); break ;;
    -h | --help) usage ;;
    *) flags+=("$1"); shift ;;
  esac
done
for v in shards cpus sim_cpus; do
  [[ ${!v} =~ ^[1-9][0-9]*$ ]] || die "--${v/_/-}: expected a whole number >= 1, got '${!v}'"
done

# The scene and flags are checked here, before anything is submitted.
check=$("$partsim" check "$scene" "${flags[@]}") || exit $?
name=$(sed -n 's/^.*: valid scene "\(.*\)"$/\1/p' <<< "$check")
frames=$(sed -n 's/^  time .* = \([0-9]*\) frames$/\1/p' <<< "$check")
[[ -n $out ]] || out=output/$name
mkdir -p "$out/logs"
out=$(realpath "$out")
[[ -n $cache ]] || cache=$(dirname "$out")/.$(basename "$out").cache
mkdir -p "$(dirname "$cache")"
cache=$(realpath -m "$cache")
logs=$out/logs

q() {  # words quoted for the job's shell
  local text
  text=$(printf '%q ' "$@")
  printf '%s' "${text% }"
}
submit() {  # submit STAGE [SBATCH_ARGS...] -- COMMAND: prints the job id
  local stage=$1
  shift
  local args=()
  while [[ $1 != -- ]]; do args+=("$1"); shift; done
  shift
  sbatch --parsable --job-name="partsim-$stage-$name" "${args[@]}" "${sbatch_opts[@]}" \
    --wrap "$*" | cut -d';' -f1
}

# The shards to render: all, or (--missing) those `partsim assemble --check` names.
if ((missing)); then
  [[ -f $cache/manifest ]] || die "--missing: $cache is not a frame cache (run without --missing first)"
  if report=$("$partsim" assemble "$out" --cache "$cache" --check --shards "$shards" 2>&1); then
    ids=""
  else
    ids=$(sed -n 's/.*shards with missing frames (of [0-9]*): \([0-9,]*\) .*/\1/p' <<< "$report")
    [[ -n $ids ]] || { echo "$report" >&2; exit 2; }
    echo "slurm-submit.sh: ${report#partsim: error: }"
  fi
else
  ids=0-$((shards - 1))
fi

sim="" arr="" after=()
if ((!missing)); then
  sim=$(submit simulate --cpus-per-task="$sim_cpus" --output="$logs/simulate-%j.log" -- \
    "export PARTSIM_THREADS=\${SLURM_CPUS_PER_TASK:-1};" \
    exec "$(q "$partsim" simulate "$scene" --cache "$cache" --quiet "${flags[@]}")")
  after=(--dependency=afterok:"$sim" --kill-on-invalid-dep=yes)
fi
if [[ -n $ids ]]; then
  arr=$(submit render "${after[@]}" --array="$ids" --cpus-per-task="$cpus" \
    --output="$logs/render-%A_%a.log" -- \
    "export LP_NUM_THREADS=\${SLURM_CPUS_PER_TASK:-1};" \
    exec "$(q "$partsim" render "$scene" --from-cache "$cache" --shard "slurm/$shards" -o "$out" --quiet)")
  after=(--dependency=afterok:"$arr" --kill-on-invalid-dep=yes)
fi
asm=$(submit assemble "${after[@]}" --cpus-per-task=1 --output="$logs/assemble-%j.log" -- \
  exec "$(q "$partsim" assemble "$out" --cache "$cache")")

if ((missing)); then
  echo "slurm-submit.sh: $name, re-submitting shards ${ids:-(none)} of $shards -> $out"
else
  echo "slurm-submit.sh: $name, $frames frames in $shards shards (~$((frames / shards)) frames each) -> $out"
fi
[[ -n $sim ]] && echo "  simulate  job $sim    -> $cache (log: $logs/simulate-$sim.log)"
if [[ -n $arr ]]; then
  echo "  render    job $arr, array $ids (--shard slurm/$shards; logs: $logs/render-${arr}_*.log)"
else
  echo "  render    nothing to re-submit: every frame is in $out"
fi
echo "  assemble  job $asm    -> $out/$name.mp4 (log: $logs/assemble-$asm.log)"
echo "jobs: simulate=${sim:-none} render=${arr:-none} assemble=$asm"
jobs=$(echo $sim $arr $asm)
echo "Watch them with: squeue -j ${jobs// /,}"
echo "A failed stage cancels the stages after it. To re-submit only the shards whose frames are"
echo "missing (then the assemble), run:"
resubmit=("$0" "$scene" --shards "$shards" -o "$out" --cache "$cache" --cpus "$cpus" --missing
  "${flags[@]}")
[[ ${#sbatch_opts[@]} -gt 0 ]] && resubmit+=(-- "${sbatch_opts[@]}")
echo "  $(q "${resubmit[@]}")"
