#!/usr/bin/env bash
# Reproduces results/frontier/profile.txt: where one RS(7,8) planning step of 10 000 simulations
# spends its time (perf, the criterion bench's step from the start state), by function, and
# results/frontier/profile-lines.txt: the samples of Agent::decide (the search loop) by source line.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo bench -p shm-scenarios --bench kernels --no-run 2>/dev/null
bench=$(ls -t target/release/deps/kernels-* | grep -v '\.d$' | head -1)
perf record -q -g -o target/frontier-perf.data "$bench" --bench shm_plan_step_rs78_10000sims --profile-time 6 >/dev/null 2>&1
perf report -i target/frontier-perf.data --no-children --percent-limit 0.5 --stdio -g none 2>/dev/null \
  | grep '%' | sed 's/  */ /g' > results/frontier/profile.txt
cat results/frontier/profile.txt
perf annotate -i target/frontier-perf.data --stdio -s 'shm_core::agent::Agent<P,B,L,_,_,_>::decide' 2>/dev/null \
  | python3 -c '
import collections, re, sys
share, line = collections.Counter(), "?"
for l in sys.stdin:
    m = re.match(r"\s+:\s+\d+\s+(.*\S)", l)
    if m:
        line = m.group(1)[:100]
        continue
    m = re.match(r"\s+([0-9.]+)\s+:\s+[0-9a-f]+:", l)
    if m:
        share[line] += float(m.group(1))
print("% of Agent::decide  source line (or the inlined function it is in)")
for k, v in share.most_common(25):
    print(f"{v:6.2f}  {k}")
' > results/frontier/profile-lines.txt
head -12 results/frontier/profile-lines.txt
