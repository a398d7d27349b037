#!/usr/bin/env bash
# Lists the dependency units that the workspace build (as the test command runs it), or the
# CLI's own build (`cargo run --release`, as the README's first command runs it), and maturin's
# build of the Python extension would compile with different features; each one is compiled
# twice, with everything that depends on it. Empty output: the Python install reuses either
# build. Fix a listed unit by adding its missing features to
# workspace-hack/Cargo.toml. Needs a nightly toolchain (cargo's --unit-graph is unstable).
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cargo +nightly build --release --workspace --exclude lyra-python --exclude lyra-flight --all-targets \
  --unit-graph -Z unstable-options >"$out/workspace.json"
cargo +nightly build --release --bin lyra \
  --unit-graph -Z unstable-options >"$out/cli.json"
cargo +nightly rustc --release -p lyra-python --lib \
  --unit-graph -Z unstable-options >"$out/python.json"
python3 - "$out/workspace.json" "$out/python.json" "$out/cli.json" <<'PY'
import json, sys

def units(path):
    """(package, target, mode) -> the feature sets it is built with."""
    found = {}
    for unit in json.load(open(path))["units"]:
        package = unit["pkg_id"].split("#")[-1]
        key = (package, unit["target"]["name"], unit["mode"])
        found.setdefault(key, set()).add(tuple(sorted(unit["features"])))
    return found

python = units(sys.argv[2])
differ = 0
for name, path in (("workspace", sys.argv[1]), ("cli", sys.argv[3])):
    other = units(path)
    for key, features in sorted(python.items()):
        if key in other and not features & other[key]:
            differ += 1
            print(f"{key[0]} ({key[2]}): python {sorted(features)}; {name} {sorted(other[key])}")
print(f"{differ} shared units differ", file=sys.stderr)
sys.exit(1 if differ else 0)
PY
