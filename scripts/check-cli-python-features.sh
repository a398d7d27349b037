#!/usr/bin/env bash
# The CLI's own build (`cargo run --release`, the README's first command) must resolve every
# shared dependency with the features the Python wheel's build gives it, or
# `pip install ./python/lyra-py` after it compiles nalgebra, parry3d, rapier3d and all of lyra
# a second time. Compares `cargo tree`'s resolved features (stable cargo, no build): every
# package and feature set of the CLI's tree must be in the wheel's. Exit 1, listing them, if not.
set -euo pipefail
cd "$(dirname "$0")/.."
tree() {
  cargo tree -p "$1" -e normal,build -f '{p} [{f}]' --prefix none --no-dedupe | sort -u
}
missing=$(comm -23 <(tree lyra) <(tree lyra-python))
if [ -n "$missing" ]; then
  echo "the CLI's build resolves these differently from the Python wheel's (add workspace-hack to the crate, or the features to workspace-hack/Cargo.toml):"
  echo "$missing"
  exit 1
fi
echo "the CLI's build and the Python wheel's resolve the same features"
