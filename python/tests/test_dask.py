"""The Dask campaign driver (python/lyra_dask): 200 runs of scenarios/campaigns/fmu_loop_mc.toml
on a LocalCluster of 2 worker processes, each through the two FMUs, give the native rayon
campaign's per-run metrics to 1e-9; an unreachable scheduler times out with a message."""
import csv
import math
import os
import subprocess
import sys
import tempfile

from conftest import FMU_DIR, LYRA, ROOT

CAMPAIGN = ROOT / "scenarios" / "campaigns" / "fmu_loop_mc.toml"
PYTHON_DIR = ROOT / "python"


def read_runs(path):
    with open(path) as f:
        return {int(r["index"]): r for r in csv.DictReader(f)}


def driver(*args):
    return subprocess.run(
        [sys.executable, "-m", "lyra_dask", str(CAMPAIGN), "--lyra", str(LYRA), "--fmu-dir", str(FMU_DIR), *args],
        cwd=PYTHON_DIR,
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_dask_local_cluster_matches_the_native_campaign_to_1e9():
    from lyra_dask import METRICS

    native_dir = tempfile.mkdtemp()
    subprocess.run([str(LYRA), "campaign", str(CAMPAIGN), "--out", native_dir, "--force"], check=True, capture_output=True)
    native = read_runs(os.path.join(native_dir, "runs.csv"))
    dask_dir = tempfile.mkdtemp()
    done = driver("--local-workers", "2", "--out", dask_dir)
    assert done.returncode == 0, done.stderr
    dask = read_runs(os.path.join(dask_dir, "runs.csv"))
    assert len(native) == len(dask) == 200
    worst = 0.0
    for i, row in native.items():
        assert row["status"] == dask[i]["status"] == "ok"
        for m in METRICS:
            a, b = float(row[m]), float(dask[i][m])
            if math.isnan(a) or math.isnan(b):
                assert math.isnan(a) and math.isnan(b), (i, m, a, b)
                continue
            worst = max(worst, abs(a - b) / max(1.0, abs(a)))
    print(f"Dask LocalCluster against rayon, 200 runs: largest metric difference {worst:.1e} (relative to max(1, |value|))")
    assert worst <= 1e-9, worst
    # The runs differ from one another: the dispersions reached the FMUs.
    spread = {float(r["max_err_angle_rad"]) for r in native.values()}
    assert len(spread) == 200


def test_unreachable_scheduler_times_out_with_a_message():
    done = driver("--scheduler", "tcp://127.0.0.1:9", "--timeout", "2", "--out", tempfile.mkdtemp())
    assert done.returncode == 2, done.stderr
    assert "no Dask scheduler answered at tcp://127.0.0.1:9 within 2 s" in done.stderr, done.stderr
