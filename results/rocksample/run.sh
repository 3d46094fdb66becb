#!/usr/bin/env bash
# Reproduces results/rocksample/ (extended RockSample, Table I). Every column except the timings
# is deterministic for the seed (host-sim/tests/reproduce.rs re-runs the first trials of every
# configuration against raw.json and dims-20-40/raw.json); times depend on the machine's load.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p host-sim
sim=target/release/shm-sim
out=results/rocksample
# Table I: raw.json, table.{md,csv}, summary.json (default settings: 100 paired trials, seed 1,
# 1000 simulations, maps 5x5,7x7,15x15, dimensions 5,10,30,50; the default output is
# results/rocksample/latest/, so the committed folder is named).
$sim rocksample --out $out
# The same settings at 20D and 40D, for the figure.
$sim rocksample --dims 20,40 --out $out/dims-20-40
# The figure from both raw files.
$sim rocksample-plot $out/raw.json $out/dims-20-40/raw.json --out $out/plot.svg
