#!/usr/bin/env bash
# Reproduces results/frontier/knobs.txt and horizon.txt: the search settings measured on their own on
# RS(7,8) (200 episodes, seed 1, one thread): the UCB1 constant, the execution-belief particle count
# and the search horizon, each against the defaults (c = 10, 1000 particles, depth 60), and the share of
# random moves in RockSample's rollout (default 50 %), the rollout's confidence threshold, and the
# tree's preferred actions (--tree-prior) with the settings above re-measured under it.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p host-sim
sim="target/release/shm-sim rocksample-classic --instance 7x8 --trials 200 --threads 1"
out=results/frontier
{
  for c in 3 5 10 20; do echo "# --ucb-c $c"; $sim --sims 1000 --ucb-c $c; done
  for n in 250 1000 4000; do echo "# --particles $n"; $sim --sims 1000 --particles $n; done
  for r in 0 25 50 75 100; do echo "# --rollout-random $r"; $sim --sims 1000 --rollout-random $r; done
  for t in 0 8 16 24 40; do echo "# --rollout-confidence $t"; $sim --sims 1000 --rollout-confidence $t; done
  for p in 10,10,16 10,0,16 10,10,16,x 0,0,8,x 0,0,16,x 0,0,24,x 0,0,32,x; do
    echo "# --tree-prior $p"; $sim --sims 1000 --tree-prior $p
  done
  for c in 5 20; do echo "# --tree-prior 0,0,16,x --ucb-c $c"; $sim --sims 1000 --tree-prior 0,0,16,x --ucb-c $c; done
  for r in 25 75; do
    echo "# --tree-prior 0,0,16,x --rollout-random $r"; $sim --sims 1000 --tree-prior 0,0,16,x --rollout-random $r
  done
  for n in 250 4000; do echo "# --tree-prior 0,0,16,x --particles $n"; $sim --sims 1000 --tree-prior 0,0,16,x --particles $n; done
} | tee $out/knobs.txt
{
  for d in 60 40 30; do echo "# --depth $d"; $sim --sims 1000,10000 --depth $d; done
} | tee $out/horizon.txt
