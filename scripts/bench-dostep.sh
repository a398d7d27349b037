#!/usr/bin/env bash
# The C ABI's overhead on a controller sample (ffi/benches/dostep.rs), two ways:
#
#   scripts/bench-dostep.sh [ROUNDS]      side by side: ROUNDS (default 9) short criterion runs
#       of `controller_model` and `fmi2_sample`, one right after the other in each round, so
#       that what the machine is doing then weighs on both; prints each round's medians and
#       difference, and the median of the differences;
#   scripts/bench-dostep.sh --instructions    instructions per iteration of each benchmark,
#       counted by valgrind's callgrind: unlike wall time the count repeats exactly, whatever
#       else the machine does, so it shows what a change to the FMI path saves. Needs valgrind.
#
# BENCHMARKS.md quotes both.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(cargo bench -p lyra-ffi --bench dostep --no-run --message-format=json 2>/dev/null |
  python3 -c 'import json,sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "dostep" and m.get("executable"):
        print(m["executable"])')

if [ "${1:-}" = "--instructions" ]; then
  out=$(mktemp -d)
  trap 'rm -rf "$out"' EXIT
  declare -A per
  for bench in controller_core controller_model fmi2_sample; do
    valgrind --tool=callgrind --callgrind-out-file="$out/$bench" "$bin" --bench "^$bench\$" \
      --profile-time 2 >/dev/null 2>&1
    # The benchmark loop's instructions, and its iterations (the calls of the routine's last step).
    total=$(callgrind_annotate --inclusive=yes "$out/$bench" | grep 'dostep.rs:criterion::bencher::Bencher<M>::iter$' | head -1 | awk '{gsub(",", "", $1); print $1}')
    case $bench in
      controller_core) callee='ThreeAxisLaw::diagnose' ;;
      controller_model) callee='Model>::refresh_outputs' ;;
      fmi2_sample) callee='fmi2DoStep' ;;
    esac
    calls=$(callgrind_annotate --tree=calling --inclusive=yes "$out/$bench" | grep -F "$callee (" | head -1 | grep -o '([0-9,]*x)' | tr -d '(),x')
    per[$bench]=$((total / calls))
    printf '%-18s %6d instructions per iteration\n' "$bench" "${per[$bench]}"
  done
  printf 'overhead of the C ABI: %d instructions (%.2f x controller_model)\n' \
    $((per[fmi2_sample] - per[controller_model])) \
    "$(python3 -c "print(${per[fmi2_sample]} / ${per[controller_model]} - 1)")"
  exit 0
fi

rounds=${1:-9}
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
