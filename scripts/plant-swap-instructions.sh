#!/usr/bin/env bash
# Instructions the closed loop executes (valgrind's callgrind, the inclusive count of
# `Simulation::run_reporting`, the loop with its observers) on the first 20 s of
# scenarios/rapier_slew.toml, without plots: as shipped (the Rapier plant at its defaults) and
# with only `plant` swapped to "analytic". Instruction counts repeat exactly for the same binary
# and input, so the ratio stands where wall-clock medians scatter (BENCHMARKS.md quotes both).
#
#   scripts/plant-swap-instructions.sh [BIN]      (default target/release/lyra)
set -euo pipefail
command -v valgrind >/dev/null || { echo "needs valgrind (apt-get install valgrind)" >&2; exit 2; }
cd "$(dirname "$0")/.."
bin=${1:-target/release/lyra}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(sed 's/^duration = 600.0$/duration = 20.0/' scenarios/rapier_slew.toml; echo "plots = false") > "$work/rapier.toml"
sed 's/^plant = "rapier"$/plant = "analytic"/' "$work/rapier.toml" > "$work/analytic.toml"
grep -q '^duration = 20.0$' "$work/rapier.toml" && grep -q '^plant = "analytic"$' "$work/analytic.toml"
declare -A count
for plant in analytic rapier; do
  valgrind --tool=callgrind --callgrind-out-file="$work/cg.out" \
    "$bin" run "$work/$plant.toml" --out "$work/out-$plant" >/dev/null 2>&1
  count[$plant]=$(callgrind_annotate --inclusive=yes --threshold=100 "$work/cg.out" 2>/dev/null |
    awk '$3 ~ /Simulation::run_reporting$/ && !n {gsub(",", "", $1); n = $1} END {print n}')
  printf '%-9s %12d instructions for 20 simulated s\n' "$plant" "${count[$plant]}"
done
python3 -c "print(f'Rapier / analytic: {${count[rapier]} / ${count[analytic]}:.0f} x')"
