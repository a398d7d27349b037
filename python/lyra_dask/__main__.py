"""python -m lyra_dask CAMPAIGN.toml (--scheduler ADDRESS | --local-workers N) [--out DIR]

Runs a lyra campaign on a Dask cluster and writes runs.csv and report.json into DIR: the same
files as `lyra campaign`, with the same runs whatever the chunking. Each worker runs chunks of
runs with lyra's native core (the `lyra` package). With --fmu, each run goes through the two
FMUs instead (the FMU cross-check; runs.csv then holds the FMU metrics).
"""

import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time


def _root():
    return os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def _write_all_or_nothing(out, files):
    """Write {name: text} into out: every file or none (a failed write leaves out as it was)."""
    os.makedirs(out, exist_ok=True)
    partial = tempfile.mkdtemp(prefix=".partial-", dir=out)
    try:
        for name, text in files.items():
            with open(os.path.join(partial, name), "w", newline="") as f:
                f.write(text)
        for name in files:
            os.replace(os.path.join(partial, name), os.path.join(out, name))
    finally:
        shutil.rmtree(partial, ignore_errors=True)


# What lyra_dask changes in Dask's configuration for the LocalCluster it starts: each worker
# runs one long native call at a time with the GIL released, so the diagnostics that sample
# Python or the event loop many times a second find nothing to see, and on a machine with a
# core per worker their CPU is taken from the runs.
LOCAL_CLUSTER_CONFIG = {
    # Dask's nannies start workers with MALLOC_TRIM_THRESHOLD_=65536, so that idle workers hand
    # memory back. Setting it also turns off glibc's adaptive mmap threshold: every run then
    # maps, faults in and unmaps its recording (about 0.3 MB a run), and a worker runs lyra
    # about 45 % slower than a plain process. None unsets it (distributed.nanny's
    # _get_env_variables).
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    # The statistical profiler samples each worker's Python stacks every 10 ms.
    "distributed.worker.profile.enabled": False,
    # The event-loop tick monitor wakes every 20 ms in the scheduler, nannies and workers.
    "distributed.admin.tick.interval": "1s",
    # The system monitors (CPU, memory, network, disk) sample every 0.5 s.
    "distributed.admin.system-monitor.interval": "5s",
    # The nannies' memory monitors poll their workers every 0.1 s; a campaign's memory is a
    # few recordings at a time.
    "distributed.worker.memory.monitor-interval": "1s",
}


def _configure_local_cluster():
    """Set LOCAL_CLUSTER_CONFIG before the LocalCluster starts.

    Workers of a cluster started elsewhere (--scheduler) keep their own configuration; give
    them the same keys in a Dask config file, e.g.
    `distributed: {nanny: {pre-spawn-environ: {MALLOC_TRIM_THRESHOLD_: null}}}`.
    """
    import dask

    dask.config.set(LOCAL_CLUSTER_CONFIG)


def _native(args, client, workers):
    import lyra

    from .native import run_campaign

    spec = os.path.abspath(args.campaign)
    parts, wall = run_campaign(spec, client, chunk=args.chunk)
    runs_csv, report = lyra.campaign_outputs(spec, parts, threads=workers, wall_s=wall)
    report["dask_workers"] = workers
    _write_all_or_nothing(args.out, {"runs.csv": runs_csv, "report.json": json.dumps(report, indent=2)})
    ok = sum(status == "ok" for part in parts for status in part["status"])
    return f"{report['campaign']}: {report['runs']} runs ({ok} ok) on {workers} Dask workers in {wall:.2f} s; results in {args.out}"


def _fmu(args, client, workers):
    import lyra

    from .campaign import run_campaign

    # The metrics every closed-loop run has, which the FMU route computes from the outputs.
    metrics = lyra.METRICS[:6]

    plan_dir = tempfile.mkdtemp(prefix="lyra_plan_")
    drawn = subprocess.run(
        [args.lyra, "campaign", args.campaign, "--plan-only", "--out", plan_dir],
        capture_output=True,
        text=True,
    )
    if drawn.returncode != 0:
        raise SystemExit(drawn.stderr.strip() or drawn.stdout.strip())
    with open(os.path.join(plan_dir, "fmu_plan.json")) as f:
        plan = json.load(f)
    started = time.perf_counter()
    results = run_campaign(
        plan,
        client,
        os.path.join(args.fmu_dir, "LyraController.fmu"),
        os.path.join(args.fmu_dir, "LyraPlant.fmu"),
    )
    wall = time.perf_counter() - started
    with tempfile.TemporaryFile("w+", newline="") as f:
        w = csv.writer(f)
        w.writerow(["index", "status"] + metrics)
        for r in results:
            w.writerow([r["run"], r["status"]] + [repr(r[m]) if r["status"] == "ok" else "" for m in metrics])
        f.seek(0)
        runs_csv = f.read()
    report = {"campaign": plan["campaign"], "route": "fmu", "runs": len(results), "dask_workers": workers, "wall_s": wall, "runs_per_s": len(results) / wall}
    _write_all_or_nothing(args.out, {"runs.csv": runs_csv, "report.json": json.dumps(report, indent=2)})
    return f"{plan['campaign']}: {len(results)} runs through the FMUs on {workers} Dask workers in {wall:.2f} s; results in {args.out}"


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m lyra_dask", description=__doc__.splitlines()[0])
    p.add_argument("campaign", help="campaign TOML file")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. tcp://10.0.0.5:8786")
    where.add_argument("--local-workers", type=int, help="start a LocalCluster of N single-threaded worker processes")
    p.add_argument("--out", default="out/dask_campaign", help="output directory")
    p.add_argument("--chunk", type=int, default=None, help="runs per task (default: about 32 tasks per worker)")
    p.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for the scheduler")
    p.add_argument("--fmu", action="store_true", help="run each run through the two FMUs (the cross-check)")
    p.add_argument("--lyra", default=os.path.join(_root(), "target", "release", "lyra"), help="the lyra binary (--fmu draws with it)")
    p.add_argument("--fmu-dir", default=os.path.join(_root(), "target", "fmu"), help="where LyraController.fmu and LyraPlant.fmu are (--fmu)")
    args = p.parse_args(argv)
    if args.local_workers is not None and args.local_workers < 1:
        p.error(f"--local-workers {args.local_workers}: at least 1")
    if args.chunk is not None and args.chunk < 1:
        p.error(f"--chunk {args.chunk}: at least 1")
    if not args.fmu:
        import lyra

        try:
            lyra.campaign_runs(os.path.abspath(args.campaign))
        except lyra.ScenarioError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2

    from dask.distributed import Client, LocalCluster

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
            _configure_local_cluster()
            cluster = LocalCluster(n_workers=args.local_workers, threads_per_worker=1, processes=True, dashboard_address=None)
            client = Client(cluster)
        workers = len(client.scheduler_info()["workers"])
        message = (_fmu if args.fmu else _native)(args, client, workers)
        client.close()
    finally:
        if cluster is not None:
            cluster.close()
    print(message)
    return 0


if __name__ == "__main__":
    sys.exit(main())
