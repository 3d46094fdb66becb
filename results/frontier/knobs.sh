#!/usr/bin/env bash
# Reproduces results/frontier/knobs.txt and horizon.txt: the search settings measured on their own on
# RS(7,8) (200 episodes, seed 1, one thread): the UCB1 constant, the execution-belief particle count
# and the search horizon, each against the defaults (c = 10, 1000 particles, depth 60), and the share of
# random moves in RockSample's rollout (default 50 %).
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p host-sim
sim="target/release/shm-sim rocksample-classic --instance 7x8 --trials 200 --threads 1"
out=results/frontier
{
  for c in 3 5 10 20; do echo "# --ucb-c $c"; $sim --sims 1000 --ucb-c $c; done
  for n in 250 1000 4000; do echo "# --particles $n"; $sim --sims 1000 --particles $n; done
  for r in 0 25 50 75 100; do echo "# --rollout-random $r"; $sim --sims 1000 --rollout-random $r; done
} | tee $out/knobs.txt
{
  for d in 60 40 30; do echo "# --depth $d"; $sim --sims 1000,10000 --depth $d; done
} | tee $out/horizon.txt
