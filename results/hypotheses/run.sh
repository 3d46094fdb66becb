#!/usr/bin/env bash
# Regenerates the committed hypothesis study (docs/cuprite.md, "Hypotheses"):
#   selection/  the H objective's two settings, chosen on a selection seed (2, 150 trials per
#               run, their per-trial CSV and figure not kept) by the fewest sensing actions to
#               P(h) ≥ 0.95 on SHM worlds: first the re-read rule at R_H = 100
#               (reread-{first,tempered,squared}), then R_H with the chosen rule (r{20,50,200};
#               R_H = 100 is reread-first). The defaults are the winners: first, 50.
#   report.{md,json,csv}, posterior.svg  the study: seed 1 (Table II's trials), 300 trials.
# About 3 minutes on two cores. Results do not depend on the number of threads.
set -euo pipefail
cd "$(dirname "$0")/../.."
select_run() {
  local d="results/hypotheses/selection/$1"; shift
  cargo run --release -q -p host-sim -- hypotheses --trials 150 --seed 2 "$@" --results "$d" > /dev/null
  rm "$d/report.csv" "$d/posterior.svg"
}
for rule in first tempered squared; do select_run "reread-$rule" --h-reread "$rule" --h-reward 100; done
for r in 20 50 200; do select_run "r$r" --h-reread first --h-reward "$r"; done
cargo run --release -q -p host-sim -- hypotheses --results results/hypotheses > /dev/null
