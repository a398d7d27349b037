#!/usr/bin/env bash
# The cost of the loop on estimated knowledge against the loop on the true state, in wall time,
# measured in pairs: the peer scenario's hour on the true state (scenarios/peer_basilisk.toml)
# and on estimated knowledge with frictionless wheels (scenarios/peer_estimated.toml without
# its friction lines: tracker, gyro, MEKF), both 36 000 control samples, flown by `lyra run`
# one right after the other, the order swapping from pair to pair. Each pair gives the ratio
# of the two loops' `sim_wall_s` (summary.json: the loop alone, set-up and plots left out);
# the median of the pairs' ratios is the figure, so that a pair which another process hit
# weighs no more than any other, and what else the machine does weighs alike on both runs of
# a pair.
#
#   scripts/knowledge-ratio.sh [PAIRS] [BIN]      (default 21 pairs, target/release/lyra)
set -euo pipefail
cd "$(dirname "$0")/.."
pairs=${1:-21}
bin=${2:-target/release/lyra}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed 's/^every = 10$/every = 10\nplots = false/' scenarios/peer_basilisk.toml > "$work/truth.toml"
sed 's/^every = 10$/every = 10\nplots = false/; /^friction = /d' scenarios/peer_estimated.toml \
  > "$work/estimated.toml"
for f in truth estimated; do
  grep -q '^plots = false$' "$work/$f.toml"
done
! grep -q '^friction = ' "$work/estimated.toml"
fly() {
  rm -rf "$work/out"
  "$bin" run "$work/$1.toml" --out "$work/out" >/dev/null
  python3 -c "import json, sys; s = json.load(open(sys.argv[1])); \
assert s['control_samples'] == 36000, s['control_samples']; print(s['sim_wall_s'])" \
    "$work/out/summary.json"
}
for k in $(seq 1 "$pairs"); do
  if [ $((k % 2)) = 1 ]; then
    t=$(fly truth)
    e=$(fly estimated)
  else
    e=$(fly estimated)
    t=$(fly truth)
  fi
  echo "$t $e"
done | python3 -c '
import statistics, sys
pairs = [tuple(map(float, line.split())) for line in sys.stdin]
ratios = sorted(e / t for t, e in pairs)
q1, median, q3 = statistics.quantiles(ratios, n=4)
print(f"{len(pairs)} pairs: truth {statistics.median(t for t, _ in pairs) * 1e3:.2f} ms, "
      f"estimated {statistics.median(e for _, e in pairs) * 1e3:.2f} ms (medians)")
print(f"estimated / truth per control sample: median {median:.2f} x "
      f"(quartiles {q1:.2f} to {q3:.2f}, range {ratios[0]:.2f} to {ratios[-1]:.2f})")
'
