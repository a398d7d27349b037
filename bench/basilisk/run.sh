#!/usr/bin/env bash
# lyra against Basilisk 2.12.1 on scenarios/peer_basilisk.toml: trajectory agreement
# over 3600 s, then µs/step of each, measured alternately, at 3600 s and 36000 s. Results go to
# target/peer_basilisk.json and BENCHMARKS.md quotes them. Not part of the test command
# (Basilisk's wheel is ~100 MB); sets up its own venv in bench/.venv. `--friction` instead flies
# the peer slew with bearing friction in both tools and prints how far apart they stay.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet --bin lyra
if [ ! -x bench/.venv/bin/python ] || ! bench/.venv/bin/python -c "import Basilisk" 2>/dev/null; then
  python3 -m venv bench/.venv
  bench/.venv/bin/pip install --quiet --disable-pip-version-check -r bench/basilisk/requirements.txt
fi
bench/.venv/bin/python bench/basilisk/peer.py "$@" 2> >(grep -v BSK_WARNING >&2)
