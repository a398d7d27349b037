#!/usr/bin/env bash
# The keep-out Monte Carlo's wall time: `lyra keepout-mc --cases 10000` on 2 threads against
# its baseline, the same command on 1 thread, run alternately three times each so that both
# see the same machine. Prints each run's report.json wall_s (the cases alone) and the median
# ratio. BENCHMARKS.md quotes it.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin lyra
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cases=${CASES:-10000}
wall() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['wall_s'])" "$1"; }
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
: > "$work/t1"
: > "$work/t2"
for round in 1 2 3; do
  for threads in 1 2; do
    ./target/release/lyra keepout-mc --cases "$cases" --threads "$threads" --out "$work/o$threads" >/dev/null
    w=$(wall "$work/o$threads/report.json")
    echo "$w" >> "$work/t$threads"
    printf "round %d  threads %d  %8.3f s\n" "$round" "$threads" "$w"
  done
done
t1=$(median < "$work/t1")
t2=$(median < "$work/t2")
printf "median: 1 thread %.3f s, 2 threads %.3f s, ratio %.2f\n" "$t1" "$t2" "$(python3 -c "print($t1/$t2)")"
cmp -s "$work/o1/cases.csv" "$work/o2/cases.csv" && echo "cases.csv identical for 1 and 2 threads"
