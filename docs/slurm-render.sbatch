#!/bin/bash
# slurm-render.sbatch — one shard of a partsim render on a Slurm cluster: array task i of n
# renders frames [i·N/n, (i+1)·N/n - 1] of the N frames in the cache into the shared output
# folder. Submit it after the simulation and before the assembly (README, "Rendering on many
# cores / many machines"):
#
#   sim=$(sbatch --parsable --wrap "partsim simulate s.toml --cache /shared/s.cache")
#   arr=$(sbatch --parsable --dependency=afterok:$sim --array=0-15 \
#           docs/slurm-render.sbatch s.toml /shared/s.cache /shared/out/s)
#   sbatch --dependency=afterok:$arr --wrap "partsim assemble /shared/out/s --scene s.toml"
#
# Arguments: SCENE.toml CACHE_DIR OUTPUT_DIR [FLAGS...] (FLAGS: the scene overrides given to
# simulate, e.g. --size 1920x1080). The cache and output folders must be on a file system all
# nodes share; shards write disjoint frames, each staged and moved in only when complete.
# The partsim binary is $PARTSIM, else `partsim` on the PATH.
#SBATCH --job-name=partsim-render
#SBATCH --cpus-per-task=2
#SBATCH --array=0-15
#SBATCH --output=partsim-render-%A_%a.log
set -euo pipefail

[[ $# -ge 3 ]] || { echo "usage: sbatch --array=0-K $0 SCENE.toml CACHE_DIR OUTPUT_DIR [FLAGS...]" >&2; exit 2; }
scene=$1 cache=$2 out=$3
shift 3
partsim=${PARTSIM:-partsim}

: "${SLURM_ARRAY_TASK_ID:?submit this script as an array job (sbatch --array=0-K)}"
min=${SLURM_ARRAY_TASK_MIN:-0}
tasks=${SLURM_ARRAY_TASK_COUNT:-$((${SLURM_ARRAY_TASK_MAX:?} - min + 1))}
task=$((SLURM_ARRAY_TASK_ID - min))
frames=$(awk '$1 == "frames" {print $2; exit}' "$cache/manifest")
[[ -n $frames ]] || { echo "$cache/manifest: no frame count (not a partsim frame cache?)" >&2; exit 2; }

first=$((task * frames / tasks)) last=$(((task + 1) * frames / tasks - 1))
if ((last < first)); then
  echo "task $task of $tasks: no frames (the cache has only $frames)"
  exit 0
fi
# llvmpipe draws with as many threads as it is given cores.
export LP_NUM_THREADS=${LP_NUM_THREADS:-${SLURM_CPUS_PER_TASK:-1}}
echo "task $task of $tasks: frames $first:$last of $frames on $(hostname)"
exec "$partsim" render "$scene" --from-cache "$cache" --frames "$first:$last" -o "$out" --quiet "$@"
