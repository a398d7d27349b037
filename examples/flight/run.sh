#!/usr/bin/env bash
# Fly a scenario with the flight library in a C loop against lyra's C plant:
#
#   bash examples/flight/run.sh SCENARIO OUT
#
# builds liblyra_flight.a (cargo build --profile flight -p lyra-flight), the CLI and lyra's C
# API (liblyra_ffi.so) if they are missing, writes OUT/flight_config.c and OUT/plant_config.c
# (lyra flight-config), compiles examples/flight/flight_loop.c with them as C99
# (-Wall -Wextra -Wpedantic -Werror) and runs it, which writes OUT/timeseries.csv with
# `lyra run`'s t, q_*, w_*, h_* and h_wheel_* columns.
# The library is linked with --gc-sections, as a flight image is: on x86-64 the prebuilt core
# refers to rust_eh_personality from unwinding tables that nothing reachable uses.
set -euo pipefail
if [ $# -ne 2 ]; then
  echo "usage: $0 SCENARIO OUT" >&2
  exit 2
fi
scenario=$1; out=$2
root="$(cd "$(dirname "$0")/../.." && pwd)"
[ -f "$root/target/flight/liblyra_flight.a" ] || (cd "$root" && cargo build --profile flight -p lyra-flight --quiet)
[ -x "$root/target/release/lyra" ] && [ -f "$root/target/release/liblyra_ffi.so" ] \
  || (cd "$root" && cargo build --release -p lyra -p lyra-ffi --quiet)
mkdir -p "$out"
"$root/target/release/lyra" flight-config "$scenario" --out "$out" >/dev/null
if [ ! -f "$out/plant_config.c" ]; then
  echo "run.sh: lyra's C plant cannot fly $scenario (see \`lyra flight-config\`)" >&2
  exit 2
fi
cc -std=c99 -Wall -Wextra -Wpedantic -Werror -O2 \
  -I"$root/flight/include" -I"$root/ffi/include" \
  "$root/examples/flight/flight_loop.c" "$out/flight_config.c" "$out/plant_config.c" \
  "$root/target/flight/liblyra_flight.a" \
  -L"$root/target/release" -llyra_ffi -Wl,-rpath,"$root/target/release" -Wl,--gc-sections -lm \
  -o "$out/flight_loop"
"$out/flight_loop" "$out/timeseries.csv"
