#!/usr/bin/env bash
# Reproduces results/cuprite/ (Table II and its sensitivity studies). The per-trial records of
# every table.json are deterministic for the seed (host-sim/tests/reproduce.rs re-runs the first
# trials of each against the committed file); times depend on the machine's load. Each .md and
# .json here also records the command that wrote it.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p host-sim
sim=target/release/shm-sim
out=results/cuprite
# The shipped model (data/cuprite/model.bin) and its training report, LDA and Table II (the
# defaults write to data/cuprite/model.bin and results/cuprite/).
$sim train
$sim lda
$sim cuprite
# The "mixed" variant (commands also in mixed/README.md).
$sim train --abundance-min 0.3 --abundance-max 0.7 --out $out/mixed/model.bin --results $out/mixed
$sim lda --abundance-min 0.3 --abundance-max 0.7 --results $out/mixed
$sim cuprite --model $out/mixed/model.bin --results $out/mixed
# The sensor-quality sweep (snr-sweep/README.md).
$sim cuprite-sweep
