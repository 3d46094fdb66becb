#!/usr/bin/env bash
# Reproduces results/anytime/e1000/: the two configurations of the RS(7,8) ≥ 21.3 target on
# 1 000 episodes (seed 1; the first 500 are the episodes of results/anytime/): the frontier's
# configuration at 8 000 simulations (today's) and the best found at ≤ 50 ms per step, the
# prior's threshold 24 at 32 000; and their paired difference. One thread each (CPU times are
# per step and thread); about 22 min of one core, 18 of them the 32 000-simulation run.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p host-sim
sim=target/release/shm-sim
out=results/anytime/e1000
mkdir -p "$out"
base=(rocksample-classic --instance 7x8 --trials 1000 --seed 1 --threads 1)
$sim "${base[@]}" --sims 8000 --tree-prior 0,0,16,x --json "$out/base-8000.json" > "$out/base-8000.txt"
$sim "${base[@]}" --sims 32000 --tree-prior 0,0,24,x --json "$out/sure24-32000.json" > "$out/sure24-32000.txt"
$sim paired --base "$out/base-8000.json" "$out/sure24-32000.json" --json "$out/paired-best.json" \
  | tee "$out/paired-best.txt"
