#!/usr/bin/env bash
# Reproduces results/anytime/rs1515-* and paired-rs1515.*: SHM on RS(15,15) at 50 000 simulations per step (about
# 100 ms of one core per step from the start state, less later in an episode), with and
# without the tree's preferred actions (--tree-prior 0,0,16,x, the setting of RS(7,8), not tuned
# here), on the first 50 of the 100 start states of DESPOT's own RockSample generator
# (data/rocksample/despot_rs1515_maps.json, trial i replays map i) and, with `seeded`, on 50
# episodes of the seeded layout (`--instance 15x15`, seed 15). One thread per run; about
# 10 min of one core each.
# Usage: bash results/anytime/rs1515.sh [despot|seeded ...]  (default: despot)
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p host-sim
sim=target/release/shm-sim
out=results/anytime
run=(rocksample-classic --trials 50 --seed 1 --sims 50000 --threads 1)
want=("${@:-despot}")
for w in ${want[*]}; do
  case "$w" in
    despot) where=(--instances data/rocksample/despot_rs1515_maps.json) ;;
    seeded) where=(--instance 15x15) ;;
    *) echo "rs1515.sh: $w is neither despot nor seeded"; exit 2 ;;
  esac
  for p in none 0,0,16,x; do
    name="rs1515-$w-$([ "$p" = none ] && echo plain || echo prior)"
    $sim "${run[@]}" "${where[@]}" --tree-prior "$p" --json "$out/$name.json" > "$out/$name.txt"
  done
done
# With and without the prior on the same maps, paired.
for w in ${want[*]}; do
  $sim paired --base "$out/rs1515-$w-plain.json" "$out/rs1515-$w-prior.json" \
    --json "$out/paired-rs1515$([ "$w" = despot ] || echo "-$w").json" \
    | tee "$out/paired-rs1515$([ "$w" = despot ] || echo "-$w").txt"
done
