#!/usr/bin/env bash
# Reproduces results/frontier/ab.txt: the search speed of the current code against an earlier
# commit (default 8532ee4, RockSample's rollout before its first-open table; 02c5972 is the
# rollout before its branch-free move, 6e6c3f6 the search loop before its branching rule
# deposited in place),
# interleaved in one run so that the machine's drift falls on both alike. Each round runs, old
# then new: the criterion step at 10 000 simulations from the RS(7,8) start state, the
# criterion rollout from a start state, and a 100-episode SHM frontier point at 10 000
# simulations (median thread-CPU time per step). Returns must be equal (the change is
# bit-identical); the medians are printed per round.
#
#   bash results/frontier/ab.sh [old-commit]
#
# Builds the old commit in a temporary worktree with its own target directory (several
# minutes); OLD_SIM and OLD_BENCH name prebuilt old binaries instead.
set -euo pipefail
cd "$(dirname "$0")/../.."
old=${1:-8532ee4}
cargo build -q --release -p host-sim
new_sim=target/release/shm-sim
new_bench=$(cargo bench -p shm-scenarios --bench kernels --no-run 2>&1 | sed -n 's/.*Executable .*(\(.*\))/\1/p')
if [ -z "${OLD_SIM:-}" ] || [ -z "${OLD_BENCH:-}" ]; then
  wt=$(mktemp -d)
  git worktree add -q --detach "$wt" "$old"
  trap 'git worktree remove --force "$wt"' EXIT
  # The old commit's kernels bench may lack the rollout bench: use the current bench file.
  cp scenarios/benches/kernels.rs "$wt/scenarios/benches/kernels.rs"
  (cd "$wt" && cargo build -q --release -p host-sim)
  OLD_SIM="$wt/target/release/shm-sim"
  OLD_BENCH=$(cd "$wt" && cargo bench -p shm-scenarios --bench kernels --no-run 2>&1 | sed -n 's/.*Executable .*(\(.*\))/\1/p')
  OLD_BENCH="$wt/$OLD_BENCH"
fi
# The criterion median of bench $1, in ns divided by $2, with two decimals.
median() { python3 -c "import json,sys; print(f\"{json.load(open(sys.argv[1]))['median']['point_estimate']/float(sys.argv[2]):.2f}\")" "target/criterion/$1/new/estimates.json" "$2"; }
out=results/frontier/ab.txt.tmp
{
  echo "old = $old, new = $(git rev-parse --short HEAD); medians, interleaved old/new"
  printf '%-6s %-4s %14s %14s %16s %12s\n' round code "step 10k (ms)" "rollout (ns)" "frontier ms/step" "return"
  for round in 1 2 3; do
    for code in old new; do
      if [ "$code" = old ]; then sim=$OLD_SIM; bench=$OLD_BENCH; else sim=$new_sim; bench=$new_bench; fi
      "$bench" --bench shm_plan_step_rs78_10000sims >/dev/null 2>&1
      step=$(median shm_plan_step_rs78_10000sims 1e6)
      "$bench" --bench rollout_rs78_start_60steps >/dev/null 2>&1
      roll=$(median rollout_rs78_start_60steps 1)
      d=$(mktemp -d)
      "$sim" frontier --problems rs78 --planners shm --sims 10000 --trials 100 --out "$d" >/dev/null
      fr=$(python3 -c "import csv,sys; r=next(csv.DictReader(open(sys.argv[1]))); print(r['median_cpu_ms'], r['return_mean'])" "$d/frontier.csv")
      rm -rf "$d"
      printf '%-6s %-4s %14s %14s %16s %12s\n' "$round" "$code" "$step" "$roll" ${fr}
    done
  done
} > "$out"
mv "$out" results/frontier/ab.txt
cat results/frontier/ab.txt
