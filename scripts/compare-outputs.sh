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
  "$old" run "$s" --out "$out/old/$n" >/dev/null 2>&1 || echo "$n: old binary failed"
  "$new" run "$s" --out "$out/new/$n" >/dev/null 2>&1 || echo "$n: new binary failed"
done
python3 scripts/compare-outputs.py "$out/old" "$out/new" "$@"
