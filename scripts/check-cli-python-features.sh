#!/usr/bin/env bash
# Two checks on the Python wheel's dependency tree (stable cargo, no build):
# - it carries none of the command line's crates: no clap, indicatif or signal-hook, and not
#   the CLI crate `lyra` itself (the wheel is built on lyra-sim and lyra-writers);
# - every package the CLI's build and the wheel's share resolves to the same features, or
#   `pip install ./python/lyra-py` after `cargo run --release` compiles nalgebra, parry3d,
#   rapier3d and all of lyra a second time.
# Exit 1, listing what is wrong, if either fails.
set -euo pipefail
cd "$(dirname "$0")/.."
tree() {
  cargo tree -q -p "$1" -e normal,build -f '{p} [{f}]' --prefix none --no-dedupe | sort -u
}
cli=$(tree lyra)
wheel=$(tree lyra-python)
cli_only=$(grep -E '^(clap|clap_builder|clap_derive|indicatif|signal-hook|lyra) v' <<<"$wheel" || true)
if [ -n "$cli_only" ]; then
  echo "the Python wheel depends on the command line's crates:"
  echo "$cli_only"
  exit 1
fi
# Package and version of every line, then the shared ones with their features.
names() { sed 's/ \[.*//' | sort -u; }
shared=$(comm -12 <(names <<<"$cli") <(names <<<"$wheel"))
pick() { grep -F -f <(sed 's/$/ [/' <<<"$shared") | sort -u; }
differ=$(comm -23 <(pick <<<"$cli") <(pick <<<"$wheel"))
if [ -n "$differ" ]; then
  echo "the CLI's build resolves these shared packages differently from the Python wheel's (add workspace-hack to the crate, or the features to workspace-hack/Cargo.toml):"
  echo "$differ"
  exit 1
fi
echo "the Python wheel has none of the CLI's crates, and the packages both build resolve the same features ($(wc -l <<<"$shared") shared)"
