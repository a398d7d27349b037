#!/usr/bin/env bash
# Coverage-guided fuzzing of the FMUs' C ABI with cargo fuzz (libFuzzer), for longer runs than
# the test command's seeded call-sequence fuzzer (ffi/tests/ffi/call_sequences.rs).
#
#   scripts/fuzz.sh [MINUTES]      (default 10)
#
# Needs the nightly toolchain (rustup toolchain install nightly) and cargo-fuzz
# (cargo install cargo-fuzz). The corpus grows in fuzz/corpus/fmi2_calls; a finding is written
# to fuzz/artifacts/fmi2_calls and ends the run with a non-zero exit, with the input that
# reproduces it (cargo +nightly fuzz run fmi2_calls fuzz/artifacts/fmi2_calls/<file>).
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
minutes=${1:-10}
seconds=$((minutes * 60))
# -timeout: a single input that runs for more than 10 s is a hang.
cargo +nightly fuzz run fmi2_calls --release -- -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -print_final_stats=1
