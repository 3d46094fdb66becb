#!/usr/bin/env bash
# Reproduces results/fuzz/long-runs.txt: every cargo-fuzz target for 10 M executions from its
# committed seed corpus (fuzz/corpus/<target>/), one after the other at nice 19, built with
# `cargo +nightly fuzz build -O -s none` (no AddressSanitizer: the core and the harnesses are
# forbid(unsafe_code)). New inputs go to a scratch corpus, never into the committed one.
# Writes one row per target: the commit, start and end (UTC), libFuzzer's executions, seconds,
# executions per second, new units and peak RSS, and the exit status (0: no crash). About 1.5 h
# on this 2-core machine next to other work. `bash results/fuzz/long-runs.sh checkpoint` runs
# one target (and rewrites only its row).
set -euo pipefail
cd "$(dirname "$0")/../.."
targets="${*:-checkpoint shard_file model_blob belief_cuprite belief_rocksample plan_step}"
out=results/fuzz/long-runs.txt
logs="$(mktemp -d)"
trap 'rm -rf "$logs"' EXIT
rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked --debug
nice -n 19 cargo +nightly fuzz build -O -s none
commit=$(git rev-parse --short HEAD)
[ -f "$out" ] || printf '%-18s %-8s %-20s %-20s %10s %7s %8s %6s %5s %3s\n' \
  target commit start end executions seconds exec/s new rss_mb rc > "$out"
for t in $targets; do
  scratch="$(mktemp -d)"
  start=$(date -u +%FT%TZ)
  rc=0
  nice -n 19 cargo +nightly fuzz run -O -s none "$t" "$scratch" "fuzz/corpus/$t" -- \
    -runs=10000000 -print_final_stats=1 > "$logs/$t.log" 2>&1 || rc=$?
  end=$(date -u +%FT%TZ)
  rm -rf "$scratch"
  stat() { grep -E "^stat::$1:" "$logs/$t.log" | awk '{print $2}'; }
  secs=$(grep -oE 'Done [0-9]+ runs in [0-9]+ second' "$logs/$t.log" | awk '{print $5}')
  row=$(printf '%-18s %-8s %-20s %-20s %10s %7s %8s %6s %5s %3s' "$t" "$commit" "$start" "$end" \
    "$(stat number_of_executed_units)" "${secs:-?}" "$(stat average_exec_per_sec)" \
    "$(stat new_units_added)" "$(stat peak_rss_mb)" "$rc")
  grep -v "^$t " "$out" > "$out.tmp" || true
  echo "$row" >> "$out.tmp"
  mv "$out.tmp" "$out"
  [ "$rc" = 0 ] || { echo "fuzz target $t FAILED:"; tail -n 40 "$logs/$t.log"; exit 1; }
done
cat "$out"
