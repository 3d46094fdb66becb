#!/usr/bin/env bash
# Reproduces results/anytime/leaf-selection/: the choice of the rollout's leaf L of
# `--rollout-leaf L` (the rollout policy for at most L steps, then the discounted value of
# driving straight east to the exit; RockSample's `set_rollout_leaf`), made on episodes the
# study does not report (seed 2, 200 episodes, RS(7,8), 32 000 simulations per step, the
# frontier's configuration otherwise), so that run.sh's leaf figures on seed 1 are not tuned
# to their own episodes: L = 0, 10, 20 and 30, paired against the full rollout on the same
# episodes (unprune-selection/base.json, the same settings without a leaf). One thread each;
# about 4 min of one core per run.
# Usage: bash results/anytime/leaf-selection.sh [NAME ...]  (leaf0, leaf10, leaf20, leaf30; default
# all; none for the table alone)
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p host-sim
sim=target/release/shm-sim
out=results/anytime/leaf-selection
mkdir -p "$out"
run=(rocksample-classic --instance 7x8 --trials 200 --seed 2 --threads 1 --sims 32000 --tree-prior 0,0,16,x)
want=("${@:-leaf0 leaf10 leaf20 leaf30}")
for name in ${want[*]}; do
  case "$name" in
    leaf0|leaf10|leaf20|leaf30) leaf=${name#leaf} ;;
    none) continue ;;
    *) echo "leaf-selection.sh: $name is none of leaf0, leaf10, leaf20, leaf30, none"; exit 2 ;;
  esac
  $sim "${run[@]}" --rollout-leaf "$leaf" --json "$out/$name.json" > "$out/$name.txt"
done
runs=()
for name in leaf0 leaf10 leaf20 leaf30; do
  [ ! -f "$out/$name.json" ] || runs+=("$out/$name.json")
done
$sim paired --base results/anytime/unprune-selection/base.json "${runs[@]}" --json "$out/paired.json" \
  | tee "$out/paired.txt"
