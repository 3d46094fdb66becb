#!/usr/bin/env bash
# Reproduces results/frontier/bench.txt: the raw search speed of one RS(7,8) planning step
# (Agent::decide from the 1000-particle start belief) at 1 000 and 10 000 simulations, and at
# 8 000 with the tree's preferred actions; criterion medians from the scenarios crate's kernels
# bench, with the simulations per second they make.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo bench -p shm-scenarios --bench kernels -- shm_plan_step >/dev/null 2>&1
for b in shm_plan_step_rs78_1000sims:1000 shm_plan_step_rs78_10000sims:10000 shm_plan_step_rs78_prior_8000sims:8000; do
  name=${b%%:*}
  sims=${b##*:}
  f="target/criterion/${name}/new/estimates.json"
  python3 -c "import json,sys; e=json.load(open(sys.argv[1])); m=e['median']['point_estimate']; print(f'{sys.argv[2]:<34} median {m/1e6:.3f} ms  {int(sys.argv[3])/(m/1e9):,.0f} simulations/s')" "$f" "$name" "$sims"
done > results/frontier/bench.txt.tmp
mv results/frontier/bench.txt.tmp results/frontier/bench.txt
cat results/frontier/bench.txt
