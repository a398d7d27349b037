#!/usr/bin/env bash
# Coverage-guided fuzzing of the C ABIs with cargo fuzz (libFuzzer), for longer runs than the
# test command's seeded fuzzers:
#   fmi2_calls    the FMI 2.0 exports (ffi/tests/ffi/call_sequences.rs's calls)
#   fmi3_calls    the FMI 3.0 exports (ffi/tests/ffi/call_sequences3.rs's calls)
#   flight_steps  the flight library's C ABI (lyra_flight_init, lyra_flight_step)
#   capi_steps    lyra's C API (ffi/include/lyra.h: the controller and plant)
#
#   scripts/fuzz.sh [MINUTES] [TARGET ...]      (default 10 minutes, each target in turn)
#
# Needs the nightly toolchain (rustup toolchain install nightly) and cargo-fuzz
# (cargo install cargo-fuzz). A target's corpus grows in fuzz/corpus/TARGET; a finding is
# written to fuzz/artifacts/TARGET and ends the run with a non-zero exit, with the input that
# reproduces it (cargo +nightly fuzz run TARGET fuzz/artifacts/TARGET/<file>).
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
minutes=${1:-10}
shift || true
seconds=$((minutes * 60))
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(fmi2_calls fmi3_calls flight_steps capi_steps)
for target in "${targets[@]}"; do
  # -timeout: a single input that runs for more than 10 s is a hang.
  cargo +nightly fuzz run "$target" --release -- -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=4096 -print_final_stats=1
done
