#!/usr/bin/env bash
# One task of a sharded job array: runs the command given after the script name. The command
# (shm-sim rocksample, shm-sim frontier, fault-campaign) reads its shard from Slurm's array
# variables (SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN + 1 of SLURM_ARRAY_TASK_COUNT) and writes
# shard-i-of-n.shard into its --out folder, through a .partial file and a rename: a task that is
# requeued writes the same bytes.
#SBATCH --requeue
#SBATCH --cpus-per-task=1
set -euo pipefail
echo "task ${SLURM_ARRAY_TASK_ID:-?} of ${SLURM_ARRAY_TASK_COUNT:-?} (job ${SLURM_ARRAY_JOB_ID:-?}) on $(hostname): $*"
exec "$@"
