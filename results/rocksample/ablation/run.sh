#!/usr/bin/env bash
# Reproduces results/rocksample/ablation/: the branching rule x descent rule ablation on Table I's
# configurations (host-sim/src/rocksample_study/ablation.rs). Every column except the timings is
# deterministic for the seed; host-sim/tests/reproduce.rs re-runs the first trials of every file.
set -euo pipefail
cd "$(dirname "$0")/../../.."
cargo build --release -p host-sim
sim=target/release/shm-sim
out=results/rocksample/ablation
# 1. Tuning sweep of the continuous baseline (CONT only), one setting changed at a time from the
#    defaults (k_o = 4, alpha_o = 0.25, node particle cap 256), 30 paired trials, 10D on each map.
tune() { # name, flags...
  local name=$1; shift
  $sim rocksample-ablation --columns cont --maps 5x5,7x7,15x15 --dims 10 --trials 30 "$@" \
    --out $out/tuning/$name
}
tune default
tune k-o=2 --k-o 2
tune k-o=8 --k-o 8
tune alpha-o=0.03 --alpha-o 0.03
tune alpha-o=0.1 --alpha-o 0.1
tune alpha-o=0.5 --alpha-o 0.5
tune node-particles=64 --node-particles 64
tune node-particles=1024 --node-particles 1024
tune alpha-o=0.03-node-particles=1024 --alpha-o 0.03 --node-particles 1024
# 2. The four columns at Table I's settings, 100 paired trials; SHM and CONT are Table I's own
#    records (taken from its raw file, whose settings must match).
$sim rocksample-ablation --trials 100 --reuse results/rocksample/raw.json --out $out
# 3. The four columns with CONT's best tuning setting (node particle cap 64), 50 paired trials.
$sim rocksample-ablation --trials 50 --node-particles 64 --out $out/cont-tuned
