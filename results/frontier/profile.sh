#!/usr/bin/env bash
# Reproduces results/frontier/profile.txt: where one RS(7,8) planning step of 10 000 simulations
# spends its time (perf, the criterion bench's step from the start state), by function.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo bench -p shm-scenarios --bench kernels --no-run 2>/dev/null
bench=$(ls -t target/release/deps/kernels-* | grep -v '\.d$' | head -1)
perf record -q -g -o target/frontier-perf.data "$bench" --bench shm_plan_step_rs78_10000sims --profile-time 6 >/dev/null 2>&1
perf report -i target/frontier-perf.data --no-children --percent-limit 0.5 --stdio -g none 2>/dev/null \
  | grep '%' | sed 's/  */ /g' > results/frontier/profile.txt
cat results/frontier/profile.txt
