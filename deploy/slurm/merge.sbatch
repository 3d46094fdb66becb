#!/usr/bin/env bash
# The merge after a sharded job array (submitted with --dependency=afterok:<array job>): runs
# the merge command given after the script name, which refuses a missing, duplicate, truncated
# or foreign shard with a message naming it.
#SBATCH --cpus-per-task=1
set -euo pipefail
echo "merge (job ${SLURM_JOB_ID:-?}) on $(hostname): $*"
exec "$@"
