#!/usr/bin/env bash
# Instructions the closed loop executes (valgrind's callgrind, inclusive count of
# Simulation::run's body) for each lyra binary given, on scenarios/peer_basilisk.toml without
# plots, recorded as shipped (every 10th sample) and every 100th, and those of the thread that
# writes timeseries.csv beside it. Instruction counts repeat
# exactly for the same binary and input, so two builds compare on a noisy machine where
# wall-clock medians do not.
#
#   scripts/loop-instructions.sh BIN [BIN ...]
set -euo pipefail
if [ $# -lt 1 ]; then
  echo "usage: $0 BIN [BIN ...]" >&2
  exit 2
fi
command -v valgrind >/dev/null || { echo "needs valgrind (apt-get install valgrind)" >&2; exit 2; }
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(cat scenarios/peer_basilisk.toml; echo "plots = false") > "$work/every10.toml"
sed 's/^every = 10$/every = 100/' "$work/every10.toml" > "$work/every100.toml"
k=0
for bin in "$@"; do
  k=$((k + 1))
  for s in every10 every100; do
    # A fresh folder each run: `lyra run` refuses one that holds files.
    # One profile per thread: the loop runs on the main thread, and timeseries.csv's writing
    # thread formats the recorded rows beside it (its whole count: write_row is generic, and
    # inlined into the thread's body).
    rm -f "$work"/cg.out*
    valgrind --tool=callgrind --separate-threads=yes --callgrind-out-file="$work/cg.out" \
      "$bin" run "$work/$s.toml" --out "$work/out-$k-$s" >/dev/null 2>&1
    n="" w=""
    for profile in "$work"/cg.out-*; do
      callgrind_annotate --inclusive=yes "$profile" > "$work/annotated"
      if grep -q run_reporting "$work/annotated"; then
        n=$(awk '/run_reporting/ {print $1; exit}' "$work/annotated")
      elif grep -q 'timeseries.rs' "$work/annotated"; then
        w=$(awk '/PROGRAM TOTALS/ {print $1; exit}' "$work/annotated")
      fi
    done
    ratio=$(python3 -c "print(f'{${w//,/} / ${n//,/}:.2f}')")
    echo "$bin $s: $n instructions; timeseries.csv's writing thread $w ($ratio x the loop)"
  done
done
