#!/usr/bin/env bash
# Reproduces results/rocksample-classic/: standard RockSample with the SHM planner, discounted
# return against simulations per step. Returns are deterministic for the seed; times depend on
# the machine's load.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p host-sim
sim=target/release/shm-sim
out=results/rocksample-classic
$sim rocksample-classic --instance 7x8 --trials 200 --sims 100,1000,10000 --threads 1 --json $out/rs78.json | tee $out/rs78.txt
$sim rocksample-classic --instance 7x8 --trials 100 --sims 100000 --json $out/rs78_100k.json | tee $out/rs78_100k.txt
$sim rocksample-classic --instance 11x11 --trials 100 --sims 5000 --json $out/rs1111.json | tee $out/rs1111.txt
$sim rocksample-classic --instance 15x15 --trials 50 --sims 5000 --max-steps 300 --json $out/rs1515.json | tee $out/rs1515.txt
