#!/usr/bin/env bash
# Instructions per flight step: lyra_flight_step alone, every 10th step of a campaign of holds
# and slews flown by the C flight loop (examples/flight/flight_loop.c, built with
# -DLYRA_STEP_COST) under valgrind's callgrind, each such step zeroed before and dumped after,
# on the true state and on the library's MEKF. Prints min, median and max per scenario and
# over the campaign. Instruction counts repeat exactly for the same build and input.
#
#   scripts/flight-step-instructions.sh [SCENARIO ...]
set -euo pipefail
command -v valgrind >/dev/null || { echo "needs valgrind (apt-get install valgrind)" >&2; exit 2; }
[ -f /usr/include/valgrind/callgrind.h ] || { echo "needs valgrind's headers (apt-get install valgrind)" >&2; exit 2; }
cd "$(dirname "$0")/.."
scenarios=("$@")
[ ${#scenarios[@]} -gt 0 ] || scenarios=(peer_basilisk quaternion_179 dcm_179 keepout_fig2_4 keepout_fig2_6_phi0 keepout_fig2_8)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cargo build --profile flight -p lyra-flight --quiet
cargo build --release -p lyra -p lyra-ffi --quiet
for name in "${scenarios[@]}"; do
  dir="$work/$name"
  target/release/lyra flight-config "scenarios/$name.toml" --out "$dir" >/dev/null
  cc -std=c99 -O2 -DLYRA_STEP_COST -Iflight/include -Iffi/include \
    examples/flight/flight_loop.c "$dir/flight_config.c" "$dir/plant_config.c" \
    target/flight/liblyra_flight.a -Ltarget/release -llyra_ffi -Wl,-rpath,"$PWD/target/release" \
    -Wl,--gc-sections -lm -o "$dir/loop"
  for mode in given mekf; do
    mkdir -p "$dir/$mode"
    arg=(); [ "$mode" = mekf ] && arg=(mekf)
    valgrind --tool=callgrind --dump-instr=no --collect-systime=no \
      --callgrind-out-file="$dir/$mode/cg" "$dir/loop" "$dir/$mode.csv" "${arg[@]}" >/dev/null 2>&1
    # Each dump after the first zeroing holds one step (the first file is the start-up).
    grep -h '^totals:' "$dir/$mode"/cg.* | awk '{print $2}' > "$dir/$mode.counts"
  done
done
python3 - "$work" "${scenarios[@]}" <<'PY'
import statistics, sys, pathlib
work = pathlib.Path(sys.argv[1])
for mode, label in (("given", "true state"), ("mekf", "MEKF")):
    everything = []
    print(f"instructions per lyra_flight_step, {label}:")
    for name in sys.argv[2:]:
        counts = [int(x) for x in (work / name / f"{mode}.counts").read_text().split()]
        everything += counts
        print(f"  {name:24s} {len(counts):6d} steps  min {min(counts):6d}  median {int(statistics.median(counts)):6d}  max {max(counts):6d}")
    print(f"  {'campaign':24s} {len(everything):6d} steps  min {min(everything):6d}  median {int(statistics.median(everything)):6d}  max {max(everything):6d}")
PY
