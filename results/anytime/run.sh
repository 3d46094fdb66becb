#!/usr/bin/env bash
# Reproduces results/anytime/: what caps SHM's return on RS(7,8) at large budgets, each suspect
# measured on its own against the frontier's configuration (--tree-prior 0,0,16,x, UCB c = 10,
# 1000 belief particles, horizon 60, 50 % random rollout moves), on the same 500 episodes
# (seed 1: trial i's rocks depend on the seed and i alone, so every run plays the same worlds),
# at 8 000 simulations per step, and the four that might pay only at large budgets (the prior's
# threshold, the UCB constant, the particles, progressive un-pruning at 2 000 visits, the count
# unprune-selection.sh chose on other episodes) at 32 000 too, and the threshold 24, the one that
# moved the return, at 128 000; the baseline at 1 000 to 32 000 and at 128 000. Each
# (configuration, budget) is one file, `<name>-<sims>.json` and `.txt`; the paired differences
# are `paired-<sims>.txt`/`.json` (each suspect against the baseline at
# that budget), `paired-budget.txt`/`.json` (every budget against 8 000) and `paired-steps.txt`
# with `paired-step-<sims>.json` (every budget against the one before it), `paired-best.txt`/`.json`
# (the threshold 24 at 32 000 against the baseline at 8 000), `paired-best-128000.txt`/`.json`
# (the same at 128 000) and `paired-sure24.txt`/`.json` (the threshold 24 at 32 000 and 128 000
# against itself at 8 000: the budget alone), and `paired-leaf-<sims>.txt`/`.json` with
# `paired-leaf-budget.txt`/`.json` (the rollout's leaf, leaf10, measured after the suspects, in
# tables of its own: against the baseline, and at 32 000 against itself at 8 000; not run at
# 128 000, as it gains nothing at 32 000). Each run takes one thread (CPU times are per step and
# thread); about 3 h 50 min of one core, of which the 128 000-simulation runs are 1 h 15 min
# (the baseline) and about 50 min (the threshold 24, which took 26 min on two threads,
# --threads 2, whose results are those of one): on the 2-core
# machine run two at once, for example
# `bash results/anytime/run.sh base & bash results/anytime/run.sh sure24 sure32 pseudo ...`,
# then `bash results/anytime/run.sh none` for the tables alone.
# Usage: bash results/anytime/run.sh [NAME ...]  (only those configurations; then the tables)
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p host-sim
sim=target/release/shm-sim
out=results/anytime
base=(rocksample-classic --instance 7x8 --trials 500 --seed 1 --threads 1)
# name | budgets | flags besides the baseline's
configs=(
  "base|1000 2000 4000 8000 16000 32000 128000|--tree-prior 0,0,16,x"
  "sure20|8000|--tree-prior 0,0,20,x"
  "sure24|8000 32000 128000|--tree-prior 0,0,24,x"
  "sure32|8000 32000|--tree-prior 0,0,32,x"
  "pseudo|8000|--tree-prior 10,10,16"
  "ucb20|8000 32000|--tree-prior 0,0,16,x --ucb-c 20"
  "ucb5|8000|--tree-prior 0,0,16,x --ucb-c 5"
  "particles4096|8000 32000|--tree-prior 0,0,16,x --particles 4096"
  "depth90|8000|--tree-prior 0,0,16,x --depth 90"
  "random25|8000|--tree-prior 0,0,16,x --rollout-random 25"
  "unprune2000|8000 32000|--tree-prior 0,0,16,x2000"
)
# Measured after the suspects above, in tables of its own (so that the suspects' Holm
# adjustments stay those of their family): the value estimate at the rollout's leaf, its
# L = 10 chosen on seed 2 by leaf-selection.sh.
late=(
  "leaf10|8000 32000|--tree-prior 0,0,16,x --rollout-leaf 10"
)
want=("$@")
for c in "${configs[@]}" "${late[@]}"; do
  IFS='|' read -r name budgets flags <<< "$c"
  if [ ${#want[@]} -gt 0 ] && ! printf '%s\n' "${want[@]}" | grep -qx "$name"; then continue; fi
  for n in $budgets; do
    # shellcheck disable=SC2086 # the flags are words
    $sim "${base[@]}" --sims "$n" $flags --json "$out/$name-$n.json" > "$out/$name-$n.txt"
  done
done
for n in 8000 32000 128000; do
  runs=()
  for c in "${configs[@]}"; do
    name="${c%%|*}"
    [ "$name" = base ] || [ ! -f "$out/$name-$n.json" ] || runs+=("$out/$name-$n.json")
  done
  [ ${#runs[@]} -eq 0 ] || $sim paired --base "$out/base-$n.json" "${runs[@]}" --json "$out/paired-$n.json" \
    | tee "$out/paired-$n.txt"
done
runs=()
for n in 1000 2000 4000 16000 32000 128000; do
  [ ! -f "$out/base-$n.json" ] || runs+=("$out/base-$n.json")
done
$sim paired --base "$out/base-8000.json" "${runs[@]}" --json "$out/paired-budget.json" | tee "$out/paired-budget.txt"
# The best configuration at ≤ 50 ms per step against today's (the baseline at 8 000).
$sim paired --base "$out/base-8000.json" "$out/sure24-32000.json" --json "$out/paired-best.json" \
  | tee "$out/paired-best.txt"
# The threshold 24, the one suspect that moved the return, at 128 000 simulations: against
# today's configuration at 8 000, and (the budget alone) against itself at 8 000.
$sim paired --base "$out/base-8000.json" "$out/sure24-128000.json" --json "$out/paired-best-128000.json" \
  | tee "$out/paired-best-128000.txt"
$sim paired --base "$out/sure24-8000.json" "$out/sure24-32000.json" "$out/sure24-128000.json" \
  --json "$out/paired-sure24.json" | tee "$out/paired-sure24.txt"
# Each budget against the one before it (does any point fall below its predecessor?).
prev=""
: > "$out/paired-steps.txt"
for n in 1000 2000 4000 8000 16000 32000 128000; do
  if [ -n "$prev" ]; then
    $sim paired --base "$out/base-$prev.json" "$out/base-$n.json" --json "$out/paired-step-$n.json" \
      | tee -a "$out/paired-steps.txt"
  fi
  prev=$n
done
# The leaf against the baseline at each budget, and (the budget alone) against itself at 8 000.
for n in 8000 32000; do
  $sim paired --base "$out/base-$n.json" "$out/leaf10-$n.json" --json "$out/paired-leaf-$n.json" \
    | tee "$out/paired-leaf-$n.txt"
done
$sim paired --base "$out/leaf10-8000.json" "$out/leaf10-32000.json" \
  --json "$out/paired-leaf-budget.json" | tee "$out/paired-leaf-budget.txt"
