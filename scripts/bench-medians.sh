#!/usr/bin/env bash
# Print the median of every criterion benchmark measured so far (target/criterion), in ns.
# Run after `cargo bench --workspace`; BENCHMARKS.md quotes these figures.
set -euo pipefail
cd "$(dirname "$0")/.."
find target/criterion -path '*/new/estimates.json' | sort | while read -r f; do
  name=${f#target/criterion/}; name=${name%/new/estimates.json}
  python3 -c "import json,sys; e=json.load(open(sys.argv[1])); print(f\"{sys.argv[2]:40s} {e['median']['point_estimate']:14.1f} ns\")" "$f" "$name"
done
