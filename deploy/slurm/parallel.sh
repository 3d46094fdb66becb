#!/usr/bin/env bash
# The one-machine fallback: the same shards as a Slurm array, run by GNU parallel (J at a time),
# then the same merge.
#
#   deploy/slurm/parallel.sh study|frontier|campaign N J OUT -- [flags]
#
# needs: parallel (apt-get install -y parallel)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
kind="${1:?study, frontier or campaign}"; n="${2:?number of shards}"; jobs="${3:?parallel jobs}"; out="${4:?output folder}"
shift 4
[ "${1:-}" = "--" ] && shift
sim="${SHM_SIM:-$root/target/release/shm-sim}"
fc="${FAULT_CAMPAIGN:-$root/target/release/fault-campaign}"
case "$kind" in
  study)    run=("$sim" rocksample "$@" --out "$out/shards");  merge=("$sim" rocksample-merge "$out/shards" --out "$out/merged");;
  frontier) run=("$sim" frontier "$@" --out "$out/shards");    merge=("$sim" frontier-merge "$out/shards" --out "$out/merged");;
  campaign) run=("$fc" "$@" --no-build --out "$out/shards");   merge=("$fc" --merge "$out/shards" --out "$out/merged");;
  *) echo "parallel.sh: unknown kind '$kind'" >&2; exit 2;;
esac
mkdir -p "$out/logs" "$out/shards"
seq 1 "$n" | parallel --will-cite -j "$jobs" --halt now,fail=1 \
  "${run[@]}" --shard "{}/$n" '>' "$out/logs/task-{}.log" '2>&1'
"${merge[@]}"
