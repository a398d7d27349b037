#!/usr/bin/env bash
# Alternate `lyra run SCENARIO` between lyra binaries and print each one's median and minimum
# `us_per_step` (summary.json). Single runs are noisy on the project's machines; alternating
# puts every binary under the same noise.
#
#   scripts/cli-us-per-step.sh RUNS SCENARIO BIN [BIN ...]
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 RUNS SCENARIO BIN [BIN ...]" >&2
  exit 2
fi
runs=$1; scenario=$2; shift 2
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for r in $(seq "$runs"); do
  i=0
  for bin in "$@"; do
    # A fresh folder each run: `lyra run` refuses one that holds results.
    "$bin" run "$scenario" --out "$out/$r-$i" >/dev/null
    python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(sys.argv[2], d['us_per_step'])" \
      "$out/$r-$i/summary.json" "$bin"
    i=$((i + 1))
  done
done | python3 -c "
import sys, statistics
r = {}
for line in sys.stdin:
    b, v = line.rsplit(None, 1)
    r.setdefault(b, []).append(float(v))
for b, v in r.items():
    print(f'{b}: median {statistics.median(v):.4f} min {min(v):.4f} us/step over {len(v)} runs')
"
