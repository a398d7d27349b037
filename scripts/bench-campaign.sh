#!/usr/bin/env bash
# Native campaigns on Dask against `lyra campaign --threads 2`, whole commands timed.
#
#   scripts/bench-campaign.sh [REPEATS]      (default 3; needs the release build and .venv
#                                             with the lyra package, as the test command makes)
#
# The base is scenarios/campaigns/fmu_loop_mc.toml's, with 10^4 and 10^5 runs. Each size runs
# `lyra campaign --threads 2` and `python -m lyra_dask --local-workers 2` (a LocalCluster of
# 2 single-threaded worker processes, started and shut down inside the command) alternately,
# REPEATS times each, and reports the medians and the efficiency: native time over Dask time,
# of the medians and, since the machine's speed drifts over minutes, the median of each
# alternate pair's ratio.
# Both write the same runs.csv (checked); `lyra campaign` also draws its histograms.
set -euo pipefail
cd "$(dirname "$0")/.."
repeats=${1:-3}
lyra=target/release/lyra
python=.venv/bin/python
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
seconds() { local t0 t1; t0=$(date +%s.%N); "$@" >/dev/null 2>&1; t1=$(date +%s.%N); echo "$t1 - $t0" | bc -l; }
median() { printf '%s\n' "$@" | sort -g | awk '{v[NR]=$1} END {print (NR % 2) ? v[(NR+1)/2] : (v[NR/2] + v[NR/2+1]) / 2}'; }
printf '%8s %12s %12s %10s %12s\n' runs native_s dask_s efficiency pair_median
for runs in 10000 100000; do
  spec="$work/mc_$runs.toml"
  sed -e "s|^base = .*|base = \"$PWD/scenarios/fmu_loop_mc_base.toml\"|" -e "s|^runs = .*|runs = $runs|" \
    scenarios/campaigns/fmu_loop_mc.toml >"$spec"
  native=() dask=()
  for _ in $(seq "$repeats"); do
    native+=("$(seconds "$lyra" campaign "$spec" --threads 2 --force --out "$work/native")")
    dask+=("$(seconds env -C python "../$python" -m lyra_dask "$spec" --local-workers 2 --out "$work/dask")")
  done
  cmp -s "$work/native/runs.csv" "$work/dask/runs.csv" || { echo "runs.csv differ at $runs runs"; exit 1; }
  n=$(median "${native[@]}"); d=$(median "${dask[@]}")
  ratios=()
  for i in "${!native[@]}"; do ratios+=("$(echo "${native[$i]} / ${dask[$i]}" | bc -l)"); done
  printf '%8d %12.2f %12.2f %10.3f %12.3f\n' "$runs" "$n" "$d" "$(echo "$n / $d" | bc -l)" "$(median "${ratios[@]}")"
  echo "         native runs: ${native[*]}"
  echo "         dask runs:   ${dask[*]}"
done
