#!/bin/bash
# slurm-render.sbatch — one shard of a partsim render on a Slurm cluster: the array task draws
# its shard of the frames in the cache (partsim render --shard slurm: shard (ID - MIN) / STEP
# of SLURM_ARRAY_TASK_COUNT, so stepped arrays such as --array=0-6:2 work too) into the shared
# output folder. scripts/slurm-submit.sh submits the three stages (simulate, this array,
# assemble) with the right dependencies; by hand (README, "Rendering on many cores / many
# machines"):
#
#   sim=$(sbatch --parsable --wrap "partsim simulate s.toml --cache /shared/s.cache")
#   arr=$(sbatch --parsable --dependency=afterok:$sim --kill-on-invalid-dep=yes --array=0-15 \
#           docs/slurm-render.sbatch s.toml /shared/s.cache /shared/out/s)
#   sbatch --dependency=afterok:$arr --kill-on-invalid-dep=yes \
#          --wrap "partsim assemble /shared/out/s --cache /shared/s.cache"
#
# Arguments: SCENE.toml CACHE_DIR OUTPUT_DIR [FLAGS...]. The size, fps, duration, ... come from
# the cache's manifest (FLAGS that contradict it are an error naming both values). PARTSIM_SHARD=slurm/N instead of the
# default `slurm` makes the task id the shard index of N shards: `sbatch --array=3,5 ...` with
# PARTSIM_SHARD=slurm/16 re-renders shards 3 and 5 of 16 only. The cache and output folders
# must be on a file system all nodes share; shards write disjoint frames, each staged and moved
# in only when complete. The partsim binary is $PARTSIM, else `partsim` on the PATH.
#SBATCH --job-name=partsim-render
#SBATCH --cpus-per-task=1
#SBATCH --array=0-15
#SBATCH --output=partsim-render-%A_%a.log
set -euo pipefail

[[ $# -ge 3 ]] || { echo "usage: sbatch --array=0-K $0 SCENE.toml CACHE_DIR OUTPUT_DIR [FLAGS...]" >&2; exit 2; }
scene=$1 cache=$2 out=$3
shift 3
# llvmpipe draws with as many threads as it is given cores: as many as the task was given.
export LP_NUM_THREADS=${LP_NUM_THREADS:-${SLURM_CPUS_PER_TASK:-1}}
exec "${PARTSIM:-partsim}" render "$scene" --from-cache "$cache" --shard "${PARTSIM_SHARD:-slurm}" \
  -o "$out" --quiet "$@"
