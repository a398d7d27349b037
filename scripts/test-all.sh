#!/usr/bin/env bash
# lyra's whole test suite, set-up included. CI (.ci/run) calls exactly this.
#
# It needs only the Rust toolchain that the machine image ships (cargo, rustfmt, clippy).
# Font files for the PNG plots come with the image (fonts-dejavu-core); when they are missing
# they are installed here from Debian's packages.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! ls /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf >/dev/null 2>&1; then
  if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    apt-get update -qq && apt-get install -y -qq fonts-dejavu-core >/dev/null
  fi
fi

echo "== format"
cargo fmt --all --check
echo "== clippy"
cargo clippy --workspace --all-targets --quiet -- -D warnings
echo "== benches compile"
cargo bench --workspace --no-run --quiet
echo "== tests"
log=$(mktemp)
trap 'rm -f "$log"' EXIT
cargo test --workspace 2>&1 | tee "$log"
# One closing line for the whole suite (cargo prints one per test binary).
awk '/^test result:/ { p += $4; f += $6 } END { printf "lyra: %d passed, %d failed\n", p, f; exit (f > 0) }' "$log"
