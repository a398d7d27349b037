#!/usr/bin/env bash
# The C ABI's overhead on a controller sample, side by side: ROUNDS (default 9) short criterion
# runs of `controller_model` and `fmi2_sample` (ffi/benches/dostep.rs), one right after the
# other in each round, so that what the machine is doing then weighs on both. Prints each
# round's medians and difference, and the median of the differences (BENCHMARKS.md).
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-9}
bin=$(cargo bench -p lyra-ffi --bench dostep --no-run --message-format=json 2>/dev/null |
  python3 -c 'import json,sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "dostep" and m.get("executable"):
        print(m["executable"])')
for _ in $(seq "$rounds"); do
  "$bin" --bench '^(controller_model|fmi2_sample)$' --warm-up-time 1 --measurement-time 2 \
    --noplot 2>/dev/null | awk '/time:/ { v = $5; if ($6 == "µs") v *= 1000; printf "%s ", v } END { print "" }'
done | python3 -c '
import statistics, sys
rows = [list(map(float, line.split())) for line in sys.stdin if line.strip()]
gaps = []
for model, fmi in rows:
    gaps.append(fmi - model)
    print(f"controller_model {model:7.1f} ns   fmi2_sample {fmi:7.1f} ns   overhead {fmi - model:6.1f} ns")
print(f"median overhead over {len(gaps)} rounds: {statistics.median(gaps):.1f} ns")'
