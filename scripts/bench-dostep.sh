#!/usr/bin/env bash
# The C ABI's overhead on a controller sample (ffi/benches/dostep.rs), two ways:
#
#   scripts/bench-dostep.sh [RUNS]      RUNS (default 3) criterion runs of `fmi2_overhead_paired`,
#       which times alternating blocks of 64 samples through the FMU's model and through the
#       exported functions and reports the median of the pairs' differences per sample, so that
#       what the machine is doing weighs on both sides alike; prints each run's estimate and
#       confidence interval, and the models' own times beside it;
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

runs=${1:-3}
for run in $(seq "$runs"); do
  "$bin" --bench '^(controller_model|fmi2_sample|fmi2_overhead_paired)$' --noplot 2>/dev/null |
    awk -v run="$run" '/^[a-z0-9_]+ +time:|^[a-z0-9_]+$/ { name = $1 }
      /time:/ { sub(/.*time: */, ""); printf "run %s  %-22s %s\n", run, name, $0 }'
done
