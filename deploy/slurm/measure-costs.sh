#!/usr/bin/env bash
# Measures what one unit of a sharded run costs on this machine, for docs/scale-out.md, into
# results/scale-out/costs.json:
#   * per injection of each committed campaign (ext78 and Cuprite on the Cortex-M4F, ext78 on
#     RV32): a shard of 20 injections (--shard 1/100 of the 2 000-injection draw) on one QEMU at
#     a time (--jobs 1), its wall time less its golden run's, over 20; and the golden run, which
#     every shard repeats once;
#   * the mean over the first 200 injections of ext78 on the Cortex-M4F (one QEMU at a time),
#     which includes the slow tail the 20-injection samples may miss;
#   * per episode of Table I (shm-sim rocksample): the mean thread-CPU seconds of an episode per
#     map, dimension and planner, from the committed results/rocksample/raw.json.
#
#   bash deploy/slurm/measure-costs.sh      (about 4 minutes; run it on an otherwise idle machine)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
cargo build -q --release -p fault-campaign
fc="$root/target/release/fault-campaign"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
rows=()
for spec in m4f:ext78 m4f:cuprite rv32:ext78; do
  board="${spec%%:*}"; config="${spec##*:}"
  # Build the firmware (not timed).
  "$fc" --board "$board" --config "$config" --injections 1 --skip-cost --out "$tmp/warm" > /dev/null 2>&1
  t0=$(date +%s.%N)
  "$fc" --board "$board" --config "$config" --injections 2000 --shard 1/100 --jobs 1 --no-build \
    --out "$tmp/$board-$config" > /dev/null 2> "$tmp/$board-$config.err"
  t1=$(date +%s.%N)
  golden=$(grep -o 'golden run [0-9.]* s' "$tmp/$board-$config.err" | head -n 1 | awk '{print $3}')
  [ -n "$golden" ] || { echo "no golden run time for $spec"; cat "$tmp/$board-$config.err"; exit 1; }
  rows+=("$board $config $t0 $t1 $golden")
done
# The first 200 injections of ext78 on the Cortex-M4F in one shard, one QEMU at a time: the
# mean over a whole slice, heavy tail included (a few injections run far longer than the rest).
t0=$(date +%s.%N)
"$fc" --board m4f --config ext78 --injections 200 --skip-cost --no-build --jobs 1 \
  --out "$tmp/slice" > /dev/null 2> "$tmp/slice.err"
t1=$(date +%s.%N)
golden=$(grep -o 'golden run [0-9.]* s' "$tmp/slice.err" | head -n 1 | awk '{print $3}')
mkdir -p results/scale-out
printf '%s\n' "${rows[@]}" | SLICE="m4f ext78 $t0 $t1 $golden" \
  python3 deploy/slurm/costs.py > results/scale-out/costs.json
echo "wrote results/scale-out/costs.json"
