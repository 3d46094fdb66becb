#!/usr/bin/env bash
# Reproduces results/frontier/: return (± 95 % CI) against the median thread-CPU time of a
# planning step, SHM and POMCPOW (with and without RockSample's tree prior), over a sweep of
# simulation budgets. Returns are deterministic
# for the seed; CPU times are this machine's (one core per worker thread).
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p host-sim
sim=target/release/shm-sim
$sim frontier --problems rs78 --sims 250,1000,2000,4000,8000,16000 --trials 200 --tree-prior none --tree-prior 0,0,16,x --out results/frontier/rs78
$sim frontier --problems rs78 --planners shm --sims 6000 --trials 200 --tree-prior 0,0,16,x --out results/frontier/rs78-prior-6k
$sim frontier --problems rs78 --planners shm --sims 10000 --trials 200 --out results/frontier/rs78-10k
$sim frontier --problems rs78 --planners shm --sims 1000,4000,16000 --trials 200 --reuse --out results/frontier/rs78-reuse
$sim frontier --problems rs1111,ext1515-50d --sims 1000,4000 --trials 100 --ext-trials 40 --out results/frontier/rs1111-ext
$sim frontier --problems rs1111 --planners shm --sims 12000 --trials 100 --out results/frontier/rs1111-12k
$sim frontier --problems rs1111 --planners shm --sims 1000,4000,12000 --trials 100 --tree-prior 0,0,16,x --out results/frontier/rs1111-prior
# RS(11,11) with the prior near 20 ms per step, on 300 episodes (one thread; about 10 min).
$sim frontier --problems rs1111 --planners shm --sims 12000,16000 --trials 300 --tree-prior 0,0,16,x --threads 1 --out results/frontier/rs1111-prior-300
# RS(7,8) with the prior extended to the right: 32 000, 64 000 and 128 000 simulations per step
# (one thread; about 70 min of one core).
$sim frontier --problems rs78 --planners shm --sims 32000,64000,128000 --trials 200 --tree-prior 0,0,16,x --threads 1 --out results/frontier/rs78-large
# RS(11,11) with the prior at 32 000 and 64 000 simulations per step (one thread; about 30 min).
$sim frontier --problems rs1111 --planners shm --sims 32000,64000 --trials 100 --tree-prior 0,0,16,x --threads 1 --out results/frontier/rs1111-large
# RS(11,11) with the prior at 128 000 simulations per step (two threads; about 12 min on both cores).
$sim frontier --problems rs1111 --planners shm --sims 128000 --trials 100 --tree-prior 0,0,16,x --threads 2 --out results/frontier/rs1111-128k
