#!/usr/bin/env bash
# The default experiment as a Slurm job array: N tasks each run one shard of
# the planned runs (environments × methods × seeds), then one dependent job
# joins the shards' directories into the tree one machine would have written
# (runs, summary.md, every summary.json and figure).
#
#   sbatch examples/slurm/experiment.sbatch              # 8 shards
#   sbatch --array=0-15 examples/slurm/experiment.sbatch # 16 shards
#
# Build once before submitting (`cargo build --release`), on a file system
# every node sees. Each shard trains (or reuses) the teachers it needs:
# training is deterministic, so every shard's teacher is the same.
#SBATCH --job-name=cadent-experiment
#SBATCH --array=0-7
#SBATCH --cpus-per-task=2
#SBATCH --time=02:00:00
#SBATCH --output=cadent-%A_%a.out
set -euo pipefail

CADENT=${CADENT:-./target/release/cadent}
OUT=${OUT:-results}
ARGS=${ARGS:-}   # e.g. ARGS="--seeds 5" for the paper's protocol

# Shard I/N of this array task (Slurm counts tasks from 0, shards from 1).
SHARD="$((SLURM_ARRAY_TASK_ID + 1))/${SLURM_ARRAY_TASK_COUNT}"
# shellcheck disable=SC2086
"$CADENT" experiment $ARGS --threads "${SLURM_CPUS_PER_TASK:-1}" \
    --shard "$SHARD" --out "$OUT-shard-$((SLURM_ARRAY_TASK_ID + 1))"

# The last task to start submits the merge, to run once every task has ended.
if [ "$SLURM_ARRAY_TASK_ID" -eq "$((SLURM_ARRAY_TASK_COUNT - 1))" ]; then
    sbatch --dependency="afterok:${SLURM_ARRAY_JOB_ID}" --job-name=cadent-merge \
        --output=cadent-merge-%j.out \
        --wrap="$CADENT merge --out $OUT $OUT-shard-*"
fi
