#!/usr/bin/env bash
# Instructions per iteration of the doStep benchmarks (ffi/benches/dostep.rs), counted by
# valgrind's callgrind: unlike wall time, the count repeats exactly whatever else the machine
# is doing, so it shows what a change to the FMI path saves. Prints each benchmark's count and
# the C ABI's overhead (fmi2_sample − controller_model). Needs valgrind (Debian's package).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(cargo bench -p lyra-ffi --bench dostep --no-run --message-format=json 2>/dev/null |
  python3 -c 'import json,sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "dostep" and m.get("executable"):
        print(m["executable"])')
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
