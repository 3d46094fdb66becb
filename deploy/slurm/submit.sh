#!/usr/bin/env bash
# Submits a sharded run to Slurm: a job array of N tasks and a merge job that waits for all of
# them (--dependency=afterok). Prints the two job ids.
#
#   deploy/slurm/submit.sh study    N OUT -- [shm-sim rocksample flags]
#   deploy/slurm/submit.sh frontier N OUT -- [shm-sim frontier flags]
#   deploy/slurm/submit.sh campaign N OUT -- [fault-campaign flags]
#
# The shards go to OUT/shards, the merged outputs to OUT/merged, the logs to OUT/logs. Set
# SHM_SIM and FAULT_CAMPAIGN to the binaries (default: target/release/ of this checkout), and
# SBATCH_ARGS for anything else sbatch should get (a partition, an account, --time). A campaign
# needs its firmware built first (run it once without --shard, or `fault-campaign --config X
# --injections 1 --skip-cost --out /tmp/warm`), and its tasks then run with --no-build.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
kind="${1:?study, frontier or campaign}"; n="${2:?number of shards}"; out="${3:?output folder}"
shift 3
[ "${1:-}" = "--" ] && shift
case "$n" in ''|*[!0-9]*|0) echo "submit.sh: N must be a positive integer, not '$n'" >&2; exit 2;; esac
sim="${SHM_SIM:-$root/target/release/shm-sim}"
fc="${FAULT_CAMPAIGN:-$root/target/release/fault-campaign}"
case "$kind" in
  study)    run=("$sim" rocksample "$@" --out "$out/shards");  merge=("$sim" rocksample-merge "$out/shards" --out "$out/merged");;
  frontier) run=("$sim" frontier "$@" --out "$out/shards");    merge=("$sim" frontier-merge "$out/shards" --out "$out/merged");;
  campaign) run=("$fc" "$@" --no-build --out "$out/shards");   merge=("$fc" --merge "$out/shards" --out "$out/merged");;
  *) echo "submit.sh: unknown kind '$kind' (study, frontier or campaign)" >&2; exit 2;;
esac
mkdir -p "$out/logs" "$out/shards"
# shellcheck disable=SC2086
array=$(sbatch --parsable ${SBATCH_ARGS:-} --job-name="shm-$kind" --array="1-$n" \
  --chdir="$root" --output="$out/logs/task-%a.log" "$root/deploy/slurm/task.sbatch" "${run[@]}")
# shellcheck disable=SC2086
merged=$(sbatch --parsable ${SBATCH_ARGS:-} --job-name="shm-$kind-merge" --dependency="afterok:$array" \
  --chdir="$root" --output="$out/logs/merge.log" "$root/deploy/slurm/merge.sbatch" "${merge[@]}")
echo "$array $merged"
