#!/bin/bash
# A viability map as a SLURM job array: each array task computes one deterministic shard, and
# merge_shards.sbatch (run once every task has ended) combines them into the map that one unsharded
# run gives.  Usage:
#   jid=$(sbatch --parsable --array=1-16 viability_array.sbatch MODEL CONTROLLER CONFIG OUTDIR)
#   sbatch --dependency=afterok:$jid merge_shards.sbatch OUTDIR
# tests/test_cluster_scripts.py runs this script with the shards as plain processes.
#SBATCH --job-name=viability
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
set -euo pipefail
model=$1 controller=$2 config=$3 out=${4:-.}
k=${SLURM_ARRAY_TASK_ID:?run under sbatch --array (or set SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT)}
n=${SLURM_ARRAY_TASK_COUNT:?run under sbatch --array (or set SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT)}
# a resubmitted task continues from the chunks its shard had finished
orthosis viability --model "$model" --controller "$controller" --config "$config" \
    --workers "${SLURM_CPUS_PER_TASK:-1}" --shard "$k/$n" --resume --out "$out/shard_$k.h5"
