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
# The training report, LDA and Table II (the defaults write under results/cuprite/latest/,
# so the committed folder is named here; the shipped blob is regenerated only by
# `shm-sim train --out data/cuprite/model.bin --replace-shipped`).
$sim train --results $out
$sim lda --results $out
$sim cuprite --results $out
# The "mixed" variant (commands also in mixed/README.md).
$sim train --abundance-min 0.3 --abundance-max 0.7 --out $out/mixed/model.bin --results $out/mixed
$sim lda --abundance-min 0.3 --abundance-max 0.7 --results $out/mixed
$sim cuprite --model $out/mixed/model.bin --results $out/mixed
# The sensor-quality sweep (snr-sweep/README.md).
$sim cuprite-sweep --results $out/snr-sweep
