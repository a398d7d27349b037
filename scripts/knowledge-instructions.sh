#!/usr/bin/env bash
# Instructions the closed loop executes (valgrind's callgrind, the inclusive count of
# `Simulation::run_reporting`, the loop with its observers) for the peer scenario's hour flown on the
# true state (scenarios/peer_basilisk.toml), on estimated knowledge with frictionless wheels
# (scenarios/peer_estimated.toml without its friction lines: tracker, gyro, MEKF) and as shipped
# (with bearing friction), and that shipped scenario on the true state (its tracker, gyro and
# estimator sections left out: the same wheels and friction), all 36 000 control samples, without plots. Instruction counts repeat exactly for the same binary and input, so the ratio stands
# where wall-clock medians scatter (BENCHMARKS.md quotes both).
#
#   scripts/knowledge-instructions.sh [BIN]      (default target/release/lyra)
set -euo pipefail
command -v valgrind >/dev/null || { echo "needs valgrind (apt-get install valgrind)" >&2; exit 2; }
cd "$(dirname "$0")/.."
bin=${1:-target/release/lyra}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
declare -A count
for name in peer_basilisk peer_estimated_frictionless peer_estimated peer_estimated_truth; do
  case $name in
    peer_basilisk) source=scenarios/peer_basilisk.toml ;;
    *) source=scenarios/peer_estimated.toml ;;
  esac
  sed 's/^every = 10$/every = 10\nplots = false/' "$source" > "$work/$name.toml"
  [ "$name" = "${name%_frictionless}" ] || sed -i '/^friction = /d' "$work/$name.toml"
  if [ "$name" = peer_estimated_truth ]; then
    # The sections of the knowledge left out, up to the next one the scenario keeps.
    sed -i 's/^knowledge = "estimated"$/knowledge = "truth"/' "$work/$name.toml"
    awk '/^\[\[star_tracker\]\]$|^\[gyro\]$|^\[estimator\]$/ {skip = 1; next}
         /^\[/ {skip = 0} !skip' "$work/$name.toml" > "$work/$name.stripped"
    mv "$work/$name.stripped" "$work/$name.toml"
    grep -q '^knowledge = "truth"$' "$work/$name.toml"
    ! grep -q 'star_tracker\|^\[gyro\]\|^\[estimator\]' "$work/$name.toml"
  fi
  grep -q '^plots = false$' "$work/$name.toml"
  valgrind --tool=callgrind --callgrind-out-file="$work/cg.out" \
    "$bin" run "$work/$name.toml" --out "$work/out-$name" >/dev/null 2>&1
  count[$name]=$(callgrind_annotate --inclusive=yes --threshold=100 "$work/cg.out" 2>/dev/null |
    awk '$3 ~ /Simulation::run_reporting$/ && !n {gsub(",", "", $1); n = $1} END {print n}')
  printf '%-28s %12d instructions, %6.0f per control sample\n' "$name" "${count[$name]}" \
    "$(python3 -c "print(${count[$name]} / 36000)")"
done
python3 -c "print(f'estimated / truth: {${count[peer_estimated_frictionless]} / ${count[peer_basilisk]}:.2f} x per control sample')"
python3 -c "print(f'estimated with friction / truth: {${count[peer_estimated]} / ${count[peer_basilisk]}:.2f} x per control sample')"
python3 -c "print(f'estimated with friction / the same wheels on the truth: {${count[peer_estimated]} / ${count[peer_estimated_truth]}:.2f} x per control sample')"
