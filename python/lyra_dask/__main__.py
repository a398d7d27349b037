"""python -m lyra_dask CAMPAIGN.toml (--scheduler ADDRESS | --local-workers N) [--out DIR]

Draws the campaign's runs with `lyra campaign --plan-only`, runs them through the FMUs on a
Dask cluster and writes runs.csv (index, status, the metrics) and report.json (wall time,
workers) into DIR.
"""

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time

from .campaign import METRICS, run_campaign


def _root():
    return os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m lyra_dask", description=__doc__.splitlines()[0])
    p.add_argument("campaign", help="campaign TOML file")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. tcp://10.0.0.5:8786")
    where.add_argument("--local-workers", type=int, help="start a LocalCluster of N worker processes")
    p.add_argument("--out", default="out/dask_campaign", help="output directory")
    p.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for the scheduler")
    p.add_argument("--lyra", default=os.path.join(_root(), "target", "release", "lyra"), help="the lyra binary")
    p.add_argument("--fmu-dir", default=os.path.join(_root(), "target", "fmu"), help="where LyraController.fmu and LyraPlant.fmu are")
    args = p.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    plan_dir = tempfile.mkdtemp(prefix="lyra_plan_")
    drawn = subprocess.run(
        [args.lyra, "campaign", args.campaign, "--plan-only", "--out", plan_dir],
        capture_output=True,
        text=True,
    )
    if drawn.returncode != 0:
        print(drawn.stderr.strip() or drawn.stdout.strip(), file=sys.stderr)
        return 2
    with open(os.path.join(plan_dir, "fmu_plan.json")) as f:
        plan = json.load(f)

    cluster = None
    try:
        if args.scheduler:
            try:
                client = Client(args.scheduler, timeout=args.timeout)
            except (OSError, TimeoutError) as e:
                print(
                    f"error: no Dask scheduler answered at {args.scheduler} within {args.timeout:g} s ({type(e).__name__}: {e})",
                    file=sys.stderr,
                )
                return 2
        else:
            cluster = LocalCluster(n_workers=args.local_workers, threads_per_worker=1, processes=True, dashboard_address=None)
            client = Client(cluster)
        workers = len(client.scheduler_info()["workers"])
        started = time.perf_counter()
        results = run_campaign(
            plan,
            client,
            os.path.join(args.fmu_dir, "LyraController.fmu"),
            os.path.join(args.fmu_dir, "LyraPlant.fmu"),
        )
        wall = time.perf_counter() - started
        client.close()
    finally:
        if cluster is not None:
            cluster.close()

    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "runs.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["index", "status"] + METRICS)
        for r in results:
            w.writerow([r["run"], r["status"]] + [repr(r[m]) if r["status"] == "ok" else "" for m in METRICS])
    with open(os.path.join(args.out, "report.json"), "w") as f:
        json.dump(
            {"campaign": plan["campaign"], "runs": len(results), "workers": workers, "wall_s": wall, "runs_per_s": len(results) / wall},
            f,
            indent=2,
        )
    print(f"{plan['campaign']}: {len(results)} runs on {workers} Dask workers in {wall:.2f} s; results in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
