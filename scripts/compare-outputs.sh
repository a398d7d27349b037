#!/usr/bin/env bash
# Run every shipped scenario with two lyra binaries and compare their timeseries.csv and
# summary.json (scripts/compare-outputs.py): identical, or the largest difference.
#
#   scripts/compare-outputs.sh OLD_BIN NEW_BIN [--tol 1e-12]
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 OLD_BIN NEW_BIN [--tol TOL]" >&2
  exit 2
fi
old=$1; new=$2; shift 2
cd "$(dirname "$0")/.."
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for s in scenarios/*.toml; do
  n=$(basename "$s" .toml)
  # Exit code 3 is a completed run that reports a violated guarantee: its outputs compare too.
  st=0; "$old" run "$s" --out "$out/old/$n" >/dev/null 2>&1 || st=$?
  [ "$st" = 0 ] || [ "$st" = 3 ] || echo "$n: old binary failed ($st)"
  st=0; "$new" run "$s" --out "$out/new/$n" >/dev/null 2>&1 || st=$?
  [ "$st" = 0 ] || [ "$st" = 3 ] || echo "$n: new binary failed ($st)"
done
python3 scripts/compare-outputs.py "$out/old" "$out/new" "$@"
