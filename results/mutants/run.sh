#!/usr/bin/env bash
# Reproduces results/mutants/: cargo-mutants 27.1.0 over every mutant of shm-core (the
# equivalent ones excluded in .cargo/mutants.toml, with their reasons), run against the core's
# own tests (--lib --tests), in four round-robin shards run one after the other. A mutant whose
# tests run past 20 s counts as caught by timeout (the tests take under 1 s; the timeouts are
# generators made to loop, such as a uniform draw that is always 1). Writes each
# shard's outcome lists (caught, missed, timeout, unviable) and summary.txt: the counts and the
# score, caught and timed-out over viable (caught + timeout + missed). About 45 min on this
# 2-core machine. `bash results/mutants/run.sh 0` runs shard 0 only (and rewrites the summary
# from the shards there are); `bash results/mutants/run.sh summary` only rewrites the summary.
set -euo pipefail
cd "$(dirname "$0")/../.."
[ "$(cargo mutants --version 2>/dev/null)" = "cargo-mutants 27.1.0" ] \
  || cargo install cargo-mutants --locked --version 27.1.0 --debug
out=results/mutants
shards="${*:-0 1 2 3}"
[ "$shards" = summary ] && shards=""
for k in $shards; do
  scratch="$(mktemp -d)"
  rc=0
  cargo mutants -p shm-core --shard "$k/4" --sharding round-robin --timeout 20 --no-shuffle \
    -o "$scratch" -- --lib --tests > "$scratch/run.log" 2>&1 || rc=$?
  case "$rc" in 0|2|3) ;; *) tail -n 40 "$scratch/run.log"; exit 1 ;; esac
  mkdir -p "$out/shard$k"
  for f in caught missed timeout unviable; do
    sort "$scratch/mutants.out/$f.txt" > "$out/shard$k/$f.txt"
  done
  rm -rf "$scratch"
done
{
  all=$(cargo mutants --list -p shm-core --no-config 2>/dev/null | wc -l)
  kept=$(cargo mutants --list -p shm-core 2>/dev/null | wc -l)
  echo "cargo-mutants $(cargo mutants --version | cut -d' ' -f2) on shm-core at $(git rev-parse --short HEAD) ($(date -u +%F)); .cargo/mutants.toml's $(grep -c "^  ['\"]" .cargo/mutants.toml) entries exclude $((all - kept)) equivalent mutants of $all"
  printf '%-7s %7s %7s %7s %7s %7s %7s\n' shard mutants caught timeout missed unviable score
  tc=0; tt=0; tm=0; tu=0
  for d in "$out"/shard*; do
    c=$(wc -l < "$d/caught.txt"); t=$(wc -l < "$d/timeout.txt"); m=$(wc -l < "$d/missed.txt"); u=$(wc -l < "$d/unviable.txt")
    tc=$((tc + c)); tt=$((tt + t)); tm=$((tm + m)); tu=$((tu + u))
    printf '%-7s %7d %7d %7d %7d %7d %6.1f%%\n' "${d##*/shard}/4" $((c + t + m + u)) "$c" "$t" "$m" "$u" "$(awk -v a=$((c + t)) -v b=$((c + t + m)) 'BEGIN{print 100 * a / b}')"
  done
  printf '%-7s %7d %7d %7d %7d %7d %6.1f%%\n' all $((tc + tt + tm + tu)) "$tc" "$tt" "$tm" "$tu" "$(awk -v a=$((tc + tt)) -v b=$((tc + tt + tm)) 'BEGIN{print 100 * a / b}')"
} > "$out/summary.txt"
cat "$out/summary.txt"
