"""The Dask campaign driver (python/lyra_dask) on LocalClusters of single-threaded worker
processes. Natively (each worker runs chunks with the `lyra` package), it writes `lyra
campaign`'s runs.csv byte for byte whatever the chunking, and still does when a worker is
killed mid-campaign. Through the FMUs, the first 50 runs of
scenarios/campaigns/fmu_loop_mc.toml give the native campaign's metrics to 1e-9. An unreachable scheduler times out with a message."""
import csv
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading

from conftest import FMU_DIR, LYRA, ROOT

CAMPAIGN = ROOT / "scenarios" / "campaigns" / "fmu_loop_mc.toml"
PYTHON_DIR = ROOT / "python"
RUNS_THROUGH_FMUS = 50


def read_runs(path):
    with open(path) as f:
        return {int(r["index"]): r for r in csv.DictReader(f)}


def driver(*args, campaign=CAMPAIGN):
    return subprocess.run(
        [sys.executable, "-m", "lyra_dask", str(campaign), "--lyra", str(LYRA), "--fmu-dir", str(FMU_DIR), *args],
        cwd=PYTHON_DIR,
        capture_output=True,
        text=True,
        timeout=600,
    )


def native_campaign(campaign):
    out = tempfile.mkdtemp()
    subprocess.run([str(LYRA), "campaign", str(campaign), "--out", out, "--force"], check=True, capture_output=True)
    return out


def read(path):
    with open(path) as f:
        return f.read()


def without_wall(report):
    return {k: v for k, v in report.items() if k not in ("wall_s", "runs_per_s", "threads", "dask_workers")}


def campaign_with_runs(runs):
    """A copy of CAMPAIGN with `runs` runs (the same seed, so the same first runs)."""
    spec = os.path.join(tempfile.mkdtemp(), f"mc_{runs}.toml")
    text = read(CAMPAIGN).replace('base = "../fmu_loop_mc_base.toml"', f'base = "{ROOT / "scenarios" / "fmu_loop_mc_base.toml"}"')
    assert "runs = 200\n" in text
    with open(spec, "w") as f:
        f.write(text.replace("runs = 200\n", f"runs = {runs}\n"))
    return spec


def test_native_dask_campaign_writes_the_clis_files_whatever_the_chunking():
    native = native_campaign(CAMPAIGN)
    for chunk in ("7", "200"):
        out = tempfile.mkdtemp()
        done = driver("--local-workers", "2", "--chunk", chunk, "--out", out)
        assert done.returncode == 0, done.stderr
        assert read(os.path.join(out, "runs.csv")) == read(os.path.join(native, "runs.csv")), chunk
        dask_report = json.loads(read(os.path.join(out, "report.json")))
        assert without_wall(dask_report) == without_wall(json.loads(read(os.path.join(native, "report.json"))))
        assert dask_report["dask_workers"] == 2


def test_a_worker_killed_mid_campaign_leaves_the_campaign_complete_and_identical():
    """SIGKILL one of two worker processes once the first chunk is back: the scheduler loses
    that worker's running and finished chunks, the nanny starts a new worker, Dask recomputes
    them, and runs.csv is still `lyra campaign`'s."""
    from dask.distributed import Client, LocalCluster, wait

    import lyra
    from lyra_dask import run_native_campaign

    spec = campaign_with_runs(2000)
    native = native_campaign(spec)
    killed = []
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as client:
        pids = client.run(os.getpid)

        def kill_one_after_the_first_chunk(futures):
            def kill():
                wait(futures, return_when="FIRST_COMPLETED")
                victim = next(iter(pids.values()))
                os.kill(victim, signal.SIGKILL)
                killed.append(victim)

            threading.Thread(target=kill).start()

        parts, _ = run_native_campaign(spec, client, chunk=40, on_submitted=kill_one_after_the_first_chunk)
        assert killed, "no worker was killed"
        after = client.run(os.getpid)
        assert killed[0] not in after.values()
    runs_csv, _ = lyra.campaign_outputs(spec, parts, threads=2, wall_s=1.0)
    assert runs_csv == read(os.path.join(native, "runs.csv"))


def test_dask_through_the_fmus_matches_the_native_campaign_to_1e9():
    import lyra

    METRICS = lyra.METRICS[:6]
    # 50 of the campaign's runs: each goes through fmpy and the two FMUs at 1/150 of native
    # speed, and the claim is per run.
    spec = campaign_with_runs(RUNS_THROUGH_FMUS)
    native_dir = native_campaign(spec)
    native = read_runs(os.path.join(native_dir, "runs.csv"))
    dask_dir = tempfile.mkdtemp()
    done = driver("--local-workers", "2", "--fmu", "--out", dask_dir, campaign=spec)
    assert done.returncode == 0, done.stderr
    dask = read_runs(os.path.join(dask_dir, "runs.csv"))
    assert len(native) == len(dask) == RUNS_THROUGH_FMUS
    worst = 0.0
    for i, row in native.items():
        assert row["status"] == dask[i]["status"] == "ok"
        for m in METRICS:
            a, b = float(row[m]), float(dask[i][m])
            if math.isnan(a) or math.isnan(b):
                assert math.isnan(a) and math.isnan(b), (i, m, a, b)
                continue
            worst = max(worst, abs(a - b) / max(1.0, abs(a)))
    print(f"Dask LocalCluster against rayon, {RUNS_THROUGH_FMUS} runs: largest metric difference {worst:.1e} (relative to max(1, |value|))")
    assert worst <= 1e-9, worst
    # The runs differ from one another: the dispersions reached the FMUs.
    spread = {float(r["max_err_angle_rad"]) for r in native.values()}
    assert len(spread) == RUNS_THROUGH_FMUS


def test_unreachable_scheduler_times_out_with_a_message():
    done = driver("--scheduler", "tcp://127.0.0.1:9", "--timeout", "2", "--out", tempfile.mkdtemp())
    assert done.returncode == 2, done.stderr
    assert "no Dask scheduler answered at tcp://127.0.0.1:9 within 2 s" in done.stderr, done.stderr


def campaign_of(folder, name, base, field, width, runs=4):
    path = os.path.join(folder, f"{name}.toml")
    with open(path, "w") as f:
        f.write(
            f'name = "{name}"\nbase = "{base}"\nruns = {runs}\nseed = 11\n\n'
            f'[[dispersion]]\nfield = "{field}"\nkind = "uniform"\nhalf_width = {width}\n'
        )
    return path


def test_every_kind_of_base_runs_natively_on_dask():
    """Three-axis, keep-out, route, desaturation and estimated-knowledge bases: Dask's parts make
    `lyra campaign`'s runs.csv byte for byte, and its report but for the wall time."""
    from dask.distributed import Client, LocalCluster

    import lyra
    from lyra_dask import run_native_campaign

    folder = tempfile.mkdtemp()
    scenarios = ROOT / "scenarios"
    short_geo = os.path.join(folder, "desat_geo_20d.toml")
    text = read(scenarios / "desat_geo.toml")
    assert "duration = 5184000.0" in text
    with open(short_geo, "w") as f:
        f.write(text.replace("duration = 5184000.0", "duration = 1728000.0"))
    campaigns = [
        campaign_of(folder, "three_axis", scenarios / "quaternion_179.toml", "controller.k_w", 0.2),
        campaign_of(folder, "keepout", scenarios / "keepout_fig2_6.toml", "keepout.zones[0].half_angle_deg", 0.3),
        campaign_of(folder, "route", scenarios / "route_l1000.toml", "reference.route.l", 100.0),
        campaign_of(folder, "desat", short_geo, "wheels[0].momentum0", 0.5),
        campaign_of(folder, "estimated", scenarios / "peer_estimated.toml", "star_tracker[0].noise_cross_arcsec", 1.0),
    ]
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as client:
        for spec in campaigns:
            native = native_campaign(spec)
            parts, wall = run_native_campaign(spec, client, chunk=1)
            runs_csv, report = lyra.campaign_outputs(spec, parts, threads=2, wall_s=wall)
            assert runs_csv == read(os.path.join(native, "runs.csv")), spec
            # Runs ran, each its own draw (an uncertified slew would be rejected, and counted).
            assert sum(p["status"] == ["ok"] for p in parts) >= 3, parts
            fixed = {"index", "status", "redraws", "reason"}
            metrics = [tuple(repr(float(v[0])) for k, v in list(p.items())[4:] if k not in fixed) for p in parts]
            assert len(set(metrics)) == len(parts), metrics
            assert without_wall(report) == without_wall(json.loads(read(os.path.join(native, "report.json"))))
