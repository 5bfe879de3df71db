#!/bin/bash
# The map from the shards of viability_array.sbatch (merge refuses shards of different grids,
# configs or models, and a set with a shard missing).  Usage: sbatch --dependency=afterok:JOBID merge_shards.sbatch OUTDIR
#SBATCH --job-name=viability-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
set -euo pipefail
out=${1:-.}
orthosis merge "$out"/shard_*.h5 --out "$out/map.h5"
