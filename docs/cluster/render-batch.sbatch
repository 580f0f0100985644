#!/bin/bash
# A batch script rendered as a Slurm array job: task i renders items i, i+N, i+2N, ... of the batch.
#   sbatch --array=0-7 docs/cluster/render-batch.sbatch review.json out/
# With the container image (docs/cluster.md) instead of an installed mdmp, set MDMP="apptainer exec
# mdmp-studio.sif mdmp" (or the site's container runtime).
#SBATCH --job-name=mdmp-render
#SBATCH --cpus-per-task=2
#SBATCH --mem=8G
#SBATCH --time=02:00:00
#SBATCH --output=logs/mdmp-render-%A_%a.log
set -euo pipefail
script=${1:?usage: sbatch --array=0-N docs/cluster/render-batch.sbatch SCRIPT.json OUT_DIR}
out=${2:-out}
shards=${SLURM_ARRAY_TASK_COUNT:-1}
index=${SLURM_ARRAY_TASK_ID:-0}
# The array may start at an offset (--array=1-8): shard numbers count from its first task.
index=$((index - ${SLURM_ARRAY_TASK_MIN:-0}))
mkdir -p logs "$out"
# A node's local disk for the prediction cache: predictions are per item, not shared between tasks.
export MDMP_CACHE=${MDMP_CACHE:-${TMPDIR:-/tmp}/mdmp-cache-$SLURM_JOB_ID}
# --resume: a requeued task (preemption, node failure) keeps what it had finished.
${MDMP:-mdmp} render "$script" --shard "$index/$shards" --out-dir "$out" --resume --threads "${SLURM_CPUS_PER_TASK:-2}"
