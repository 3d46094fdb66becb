#!/usr/bin/env bash
# Reproduces results/anytime/rs1111/: the prior's threshold 24, the one setting that moved
# RS(7,8)'s return (run.sh), on RS(11,11) near the anytime issue's 20 ms per step: the
# frontier's configuration (--tree-prior 0,0,16,x) and the threshold 24 at 12 000 and 16 000
# simulations, on the 300 episodes of results/frontier/rs1111-prior-300/ (seed 1), paired.
# Chosen on RS(7,8) and run once here, not tuned to these episodes. One thread per run;
# about 5 min of one core each (two at once on the 2-core machine).
# Usage: bash results/anytime/rs1111.sh [NAME ...]  (sure16, sure24; default both; none for
# the tables alone)
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p host-sim
sim=target/release/shm-sim
out=results/anytime/rs1111
mkdir -p "$out"
want=("${@:-sure16 sure24}")
for name in ${want[*]}; do
  case "$name" in
    sure16|sure24) sure=${name#sure} ;;
    none) continue ;;
    *) echo "rs1111.sh: $name is none of sure16, sure24, none"; exit 2 ;;
  esac
  for n in 12000 16000; do
    $sim rocksample-classic --instance 11x11 --trials 300 --seed 1 --threads 1 --sims "$n" \
      --tree-prior "0,0,$sure,x" --json "$out/$name-$n.json" > "$out/$name-$n.txt"
  done
done
for n in 12000 16000; do
  $sim paired --base "$out/sure16-$n.json" "$out/sure24-$n.json" --json "$out/paired-$n.json" \
    | tee "$out/paired-$n.txt"
done
