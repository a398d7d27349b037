#!/usr/bin/env bash
# Campaign scaling (issue 8), a timed run: the native campaign's throughput against threads
# (1, 2) and runs (10^3, 10^4), and a Dask LocalCluster of 2 worker processes running the same
# campaign through the FMUs, against the native run on 2 threads. Each figure is the median of
# three repeats of `lyra campaign` (its report.json wall_s: the runs alone) or of the Dask
# driver (its report.json wall_s: from submission to the last result).
# Needs the release binary and the FMUs (cargo build --release; cargo xtask fmu) and the test
# venv (.venv, made by scripts/test-all.sh, or here).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin lyra
cargo xtask fmu >/dev/null
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c "import distributed" 2>/dev/null; then
  python3 -m venv .venv
  .venv/bin/pip install --quiet --disable-pip-version-check -r python/requirements-test.txt
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
campaign=scenarios/campaigns/fmu_loop_mc.toml
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
wall() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['wall_s'])" "$1"; }
with_runs() {
  sed -e "s/^runs = .*/runs = $1/" -e "s#^base = \"../#base = \"$PWD/scenarios/#" "$campaign" > "$work/c$1.toml"
  echo "$work/c$1.toml"
}
printf "%-34s %8s %10s %12s\n" "case" "runs" "wall_s" "runs_per_s"
for n in 1000 10000; do
  file=$(with_runs "$n")
  for threads in 1 2; do
    w=$(for _ in 1 2 3; do
      ./target/release/lyra campaign "$file" --threads "$threads" --out "$work/o" --force >/dev/null
      wall "$work/o/report.json"
    done | median)
    printf "%-34s %8d %10.3f %12.0f\n" "native, $threads thread(s)" "$n" "$w" "$(python3 -c "print($n/$w)")"
  done
done
n=200
file=$(with_runs "$n")
native=$(for _ in 1 2 3; do
  ./target/release/lyra campaign "$file" --threads 2 --out "$work/o" --force >/dev/null
  wall "$work/o/report.json"
done | median)
dask=$(for _ in 1 2 3; do
  (cd python && ../.venv/bin/python -m lyra_dask "$file" --local-workers 2 --out "$work/d" >/dev/null)
  wall "$work/d/report.json"
done | median)
printf "%-34s %8d %10.3f %12.0f\n" "native, 2 threads" "$n" "$native" "$(python3 -c "print($n/$native)")"
printf "%-34s %8d %10.3f %12.0f\n" "Dask LocalCluster, 2 processes" "$n" "$dask" "$(python3 -c "print($n/$dask)")"
python3 -c "print(f'Dask efficiency against the native run: {$native/$dask:.4f}')"
