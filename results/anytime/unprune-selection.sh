#!/usr/bin/env bash
# Reproduces results/anytime/unprune-selection/: the choice of the un-pruning count N of
# `--tree-prior 0,0,16,xN` (an exclusive prior that lets a node visited N times try every
# legal action), made on episodes the study does not report (seed 2, 200 episodes, RS(7,8),
# 32 000 simulations per step) so that run.sh's unprune figures on seed 1 are not tuned to
# their own episodes: the plain exclusive prior and N = 500, 2 000 and 8 000, paired. One
# thread each; about 5 min of one core per run.
# Usage: bash results/anytime/unprune-selection.sh [NAME ...]  (base, x500, x2000, x8000;
# default all; then the table)
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p host-sim
sim=target/release/shm-sim
out=results/anytime/unprune-selection
mkdir -p "$out"
run=(rocksample-classic --instance 7x8 --trials 200 --seed 2 --threads 1 --sims 32000)
want=("${@:-base x500 x2000 x8000}")
for name in ${want[*]}; do
  case "$name" in
    base) prior=0,0,16,x ;;
    x500|x2000|x8000) prior="0,0,16,$name" ;;
    none) continue ;;
    *) echo "unprune-selection.sh: $name is none of base, x500, x2000, x8000"; exit 2 ;;
  esac
  $sim "${run[@]}" --tree-prior "$prior" --json "$out/$name.json" > "$out/$name.txt"
done
runs=()
for name in x500 x2000 x8000; do
  [ ! -f "$out/$name.json" ] || runs+=("$out/$name.json")
done
$sim paired --base "$out/base.json" "${runs[@]}" --json "$out/paired.json" | tee "$out/paired.txt"
