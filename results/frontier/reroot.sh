#!/usr/bin/env bash
# Reproduces results/frontier/reroot.txt: re-rooting one RS(7,8) step's tree (1000 and 10 000
# simulations) at the most visited grandchild, in place (Tree::reroot) and into a second arena
# (Tree::reroot_into); criterion medians from the scenarios crate's kernels bench.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo bench -p shm-scenarios --bench kernels -- reroot 2>&1 | grep '^reroot after' > results/frontier/reroot.txt.tmp
for sims in 1000 10000; do
  for v in in_place into; do
    f="target/criterion/reroot/${v}_rs78_${sims}sims/new/estimates.json"
    python3 -c "import json,sys; e=json.load(open(sys.argv[1])); print(f'{sys.argv[2]:<9} {sys.argv[3]:>6} simulations: median {e[\"median\"][\"point_estimate\"]/1000:.3f} us')" "$f" "$v" "$sims"
  done
done >> results/frontier/reroot.txt.tmp
mv results/frontier/reroot.txt.tmp results/frontier/reroot.txt
cat results/frontier/reroot.txt
