"""The Python package `lyra` (python/lyra-py) against the `lyra` command line it shares its core
with: the same time series bit for bit, the same summaries, files, errors, campaign rows and
design answers; and the GIL released while simulating."""
import csv
import json
import math
import os
import subprocess
import tempfile
import sys
import threading
import time
import tomllib

import numpy as np
import pytest

import lyra
from conftest import LYRA, ROOT

SCENARIOS = ROOT / "scenarios"
# One of each kind: a chapter-1 law from 179°, a certified keep-out slew, a route imaged by a
# push-broom camera, chapter 4's wheel desaturation, and a law flown on estimated knowledge.
KINDS = ["quaternion_179", "keepout_fig2_4", "route_l1000", "desat_geo", "peer_estimated"]
# What differs from one run to the next of the same scenario: the wall-clock figures.
WALL = {"sim_wall_s", "us_per_step", "plots"}


def cli_run(name, out):
    done = subprocess.run([str(LYRA), "run", str(SCENARIOS / f"{name}.toml"), "--out", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return out


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in r] for r in rows[1:]]


def without_wall(d):
    if isinstance(d, dict):
        return {k: without_wall(v) for k, v in d.items() if k not in WALL}
    return d


@pytest.fixture(scope="module")
def cli_outputs():
    root = tempfile.mkdtemp()
    return {name: cli_run(name, os.path.join(root, name)) for name in KINDS}


@pytest.mark.parametrize("name", KINDS)
def test_the_time_series_are_the_clis_bit_for_bit(name, cli_outputs):
    """timeseries.csv writes each f64 in its shortest exact form, so reading it back gives the
    same bits: the package's arrays must equal it exactly, column for column."""
    run = lyra.run(SCENARIOS / f"{name}.toml")
    header, rows = read_csv(os.path.join(cli_outputs[name], "timeseries.csv"))
    assert run.columns == header
    ts = run.timeseries
    assert list(ts) == header
    for k, column in enumerate(header):
        expected = np.array([r[k] for r in rows])
        got = ts[column]
        assert got.dtype == np.float64 and got.shape == expected.shape, column
        same = (got == expected) | (np.isnan(got) & np.isnan(expected))
        assert same.all(), (column, np.flatnonzero(~same)[:5])


@pytest.mark.parametrize("name", KINDS)
def test_the_summary_and_the_files_are_the_clis(name, cli_outputs):
    run = lyra.run(str(SCENARIOS / f"{name}.toml"))
    with open(os.path.join(cli_outputs[name], "summary.json")) as f:
        cli_summary = json.load(f)
    assert without_wall(run.summary) == without_wall(cli_summary)
    out = tempfile.mkdtemp()
    run.write(out)
    assert sorted(os.listdir(out)) == sorted(os.listdir(cli_outputs[name]))
    with open(os.path.join(out, "timeseries.csv")) as a, open(os.path.join(cli_outputs[name], "timeseries.csv")) as b:
        assert a.read() == b.read()
    with open(os.path.join(out, "summary.json")) as f:
        assert without_wall(json.load(f)) == without_wall(cli_summary)


def test_a_slew_has_its_plan_and_other_runs_none():
    slew = lyra.run(SCENARIOS / "keepout_fig2_4.toml")
    plan = slew.plan
    assert plan == slew.summary["slew"]["plan"]
    # The certificate for the sampled, saturating loop is there, and certifies.
    assert plan["certificate"] is not None and plan["v0"] > 0.0
    assert slew.violation is None
    assert lyra.run(SCENARIOS / "quaternion_179.toml").plan is None


def test_a_violation_is_reported_not_raised():
    """keepout_violation.toml enters a zone (lyra run exits with 3): the package returns the run
    and says so, in the CLI's words."""
    run = lyra.run(SCENARIOS / "keepout_violation.toml")
    done = subprocess.run([str(LYRA), "run", str(SCENARIOS / "keepout_violation.toml"), "--out", tempfile.mkdtemp()], capture_output=True, text=True)
    assert done.returncode == 3
    assert run.violation is not None and run.violation in done.stderr


def test_a_failed_run_raises_with_what_it_recorded():
    """A disturbance far past the wheels' torque limit spins the body up until its state
    overflows: lyra.SimulationError, whose `run` holds the samples recorded until then, marked
    as the CLI marks them (status "failed", the saturation named, the time)."""
    text = (SCENARIOS / "peer_basilisk.toml").read_text().replace("every = 10", "every = 1")
    text += '\n[[disturbance]]\nkind = "constant"\ntorque = [1.0e3, 2.0e3, -1.5e3]\n'
    with pytest.raises(lyra.SimulationError) as caught:
        lyra.run(text, base_dir=SCENARIOS)
    assert "non-finite" in str(caught.value) and "torque limit" in str(caught.value)
    partial = caught.value.run
    summary = partial.summary
    assert summary["status"] == "failed"
    assert "torque limit" in summary["status_reason"]
    t = partial.timeseries["t"]
    assert len(t) == round(summary["status_t_s"] / 0.1)
    assert np.all(np.diff(t) > 0)


def test_text_and_dict_scenarios_run_as_the_file_does():
    path = SCENARIOS / "quaternion_179.toml"
    text = path.read_text()
    with open(path, "rb") as f:
        table = tomllib.load(f)
    base = lyra.run(path).timeseries["err_angle"]
    for scenario in (text, table):
        assert np.array_equal(lyra.run(scenario, base_dir=SCENARIOS).timeseries["err_angle"], base)


def test_to_pandas_keeps_the_columns():
    run = lyra.run(SCENARIOS / "quaternion_179.toml")
    df = run.to_pandas()
    assert list(df.columns) == run.columns and len(df) == len(run.timeseries["t"])


def test_a_bad_scenario_raises_scenario_error_with_the_clis_message():
    """The error's attributes locate the fault, and its message is the CLI's line."""
    text = (SCENARIOS / "quaternion_179.toml").read_text()
    assert "control_period = 0.1\n" in text
    bad = text.replace("control_period = 0.1\n", "control_period = -0.5\n")
    line = bad[: bad.index("control_period = -0.5")].count("\n") + 1
    path = os.path.join(tempfile.mkdtemp(), "bad.toml")
    with open(path, "w") as f:
        f.write(bad)
    with pytest.raises(lyra.ScenarioError) as caught:
        lyra.run(path)
    e = caught.value
    assert (e.file, e.line, e.field, e.value) == (path, line, "control_period", "-0.5")
    done = subprocess.run([str(LYRA), "run", path, "--out", tempfile.mkdtemp()], capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.strip() == f"error: {e}"
    assert isinstance(e, ValueError)


def test_an_unknown_or_mistyped_field_is_named_and_a_missing_file_is_not_found():
    text = (SCENARIOS / "quaternion_179.toml").read_text()
    assert "k_q = " in text
    with pytest.raises(lyra.ScenarioError) as caught:
        lyra.run(text.replace("k_q = ", "k_qq = "), base_dir=SCENARIOS)
    assert caught.value.field == "controller.k_qq", caught.value
    with pytest.raises(lyra.ScenarioError) as caught:
        lyra.run(text.replace("duration = ", 'duration = "600 s" #'), base_dir=SCENARIOS)
    assert caught.value.field == "duration", caught.value
    missing = os.path.join(tempfile.mkdtemp(), "no_such.toml")
    with pytest.raises(FileNotFoundError) as caught:
        lyra.run(missing)
    assert caught.value.filename == missing


def refusals_in_a_child(setup, calls, timeout=60):
    """What each of `calls` (expressions, after the statements `setup`) raises, lyra's error
    as its message, or "returned": made in a child process, where a call that crashes or aborts
    Python fails the calling test instead of ending the suite."""
    child = "import itertools, lyra\n" + setup + "\nfor call in [" + ", ".join(f"lambda: {c}" for c in calls) + """]:
    try:
        call()
        print("returned")
    except (lyra.ScenarioError, lyra.ArgumentError) as e:
        print(e)
"""
    done = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, (done.returncode, done.stderr[-500:])
    return done.stdout.rstrip("\n").split("\n")


def test_a_dict_that_holds_itself_or_nests_past_any_scenario_is_refused_by_field():
    """A scenario dict is turned into TOML container by container: one that holds itself, or
    lists nested 100 000 deep, would recurse until the stack overflowed and Python died. Each
    is refused at the field where it passes 64 levels (a key path of 64 names, or "deep" and
    63 indices), without the value's repr."""
    setup = """
looped = {"name": "x"}
looped["spacecraft"] = looped
deep = []
for _ in range(100_000):
    deep = [deep]
"""
    why = "nests containers more than 64 deep (a scenario needs a few; does a dict or list hold itself?)"
    assert refusals_in_a_child(setup, ["lyra.run(looped)", 'lyra.run({"name": "x", "deep": deep})']) == [
        f"<dict>: {'.'.join(['spacecraft'] * 64)}: {why}",
        f"<dict>: deep{'[0]' * 63}: {why}",
    ]


def test_a_huge_sequence_of_figures_is_refused_before_it_is_read():
    """`inertia` and a per-axis `m_max` are read into a buffer sized from the sequence's len():
    range(10**12) would abort the process on an allocation of terabytes. Refused by name, with
    its length, before a value is read."""
    calls = ["lyra.bounds(range(10**12), m_max=1e-4, k_a=1.0, k_w=5.0)",
             "lyra.design([2, 3, 4], m_max=range(10**12), attitude_rad=1e-3, rate_rad_s=1e-3)"]
    assert refusals_in_a_child("", calls) == [
        "inertia takes one value for each principal axis; got a sequence of 1000000000000",
        "m_max takes one value for each principal axis; got a sequence of 1000000000000",
    ]


def test_records_past_the_output_limit_are_refused_before_the_run():
    """peer_basilisk records 3602 rows of 30 columns, about 2.6 MiB of CSV: refused under a
    1 MiB limit, naming the key that spaces the records; a ten-year run under the default."""
    with pytest.raises(lyra.ScenarioError) as caught:
        lyra.run(SCENARIOS / "peer_basilisk.toml", max_output=1 << 20)
    assert caught.value.field == "output.every", caught.value
    text = (SCENARIOS / "peer_basilisk.toml").read_text().replace("duration = 3600.0", "duration = 315576000.0")
    with pytest.raises(lyra.ScenarioError) as caught:
        lyra.run(text, base_dir=SCENARIOS)
    assert "GiB" in str(caught.value)
    assert lyra.run(SCENARIOS / "peer_basilisk.toml", max_output=10 << 20).summary["steps"] == 36000


def test_a_dict_that_has_no_toml_form_names_the_field():
    with pytest.raises(lyra.ScenarioError) as caught:
        lyra.run({"name": "x", "spacecraft": {"inertia": [1.0, object(), 3.0]}})
    assert caught.value.field == "spacecraft.inertia[1]" and caught.value.file == "<dict>"
    for wrong in (3.5, b"duration = 1.0"):
        with pytest.raises(lyra.ScenarioError) as caught:
            lyra.run(wrong)
        assert (caught.value.field, caught.value.file) == ("scenario", "<argument>"), caught.value
        assert f"not {type(wrong).__name__}" in str(caught.value)


def test_progress_is_reported_and_its_exception_raised():
    seen = []
    lyra.run(SCENARIOS / "quaternion_179.toml", progress=seen.append)
    assert seen and seen[-1] == 1.0 and seen == sorted(seen) and len(seen) <= 102

    def fails(_):
        raise KeyError("from the callback")

    with pytest.raises(KeyError):
        lyra.run(SCENARIOS / "quaternion_179.toml", progress=fails)


def test_two_threads_simulate_at_once():
    """With the GIL released, two runs in two threads overlap: each thread's progress callback
    is called while the other run is still between its first and last report."""
    spans = {}
    # The Basilisk peer scenario, ten times as long (about half a second of simulation),
    # recording every 100th sample.
    text = (SCENARIOS / "peer_basilisk.toml").read_text()
    assert "duration = 3600.0\n" in text and "[output]\nevery = 10\n" in text
    long = text.replace("duration = 3600.0\n", "duration = 36000.0\n").replace("[output]\nevery = 10\n", "[output]\nevery = 100\n")

    def run(key):
        stamps = []
        lyra.run(long, base_dir=SCENARIOS, progress=lambda f: stamps.append(time.perf_counter()))
        spans[key] = (stamps[0], stamps[-1])

    started = time.perf_counter()
    threads = [threading.Thread(target=run, args=(k,)) for k in "ab"]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    together = time.perf_counter() - started
    started = time.perf_counter()
    run("c")
    run("d")
    apart = time.perf_counter() - started
    (a0, a1), (b0, b1) = spans["a"], spans["b"]
    print(f"two runs in two threads: {together:.2f} s; one after the other: {apart:.2f} s")
    assert a0 < b1 and b0 < a1, spans


@pytest.mark.parametrize(
    "call, args",
    [
        (lambda: lyra.bounds([2.0, 3.0, 4.0], law="quaternion", k_q=0.8, k_w=1.5, m_max=1e-3), ["bounds", "--inertia", "2,3,4", "--law", "quaternion", "--k-q", "0.8", "--k-w", "1.5", "--m-max", "1e-3"]),
        (lambda: lyra.bounds([2.0, 3.0, 4.0], law="mrp", k=0.05, p=0.5, m_max=1e-4), ["bounds", "--inertia", "2,3,4", "--law", "mrp", "--k", "0.05", "--p", "0.5", "--m-max", "1e-4"]),
        (lambda: lyra.bounds([2.0, 3.0, 4.0], k_a=0.1, k_w=1.2, m_max=1e-3, knowledge_deg=0.01, period_s=0.2, delay_s=0.1), ["bounds", "--inertia", "2,3,4", "--k-a", "0.1", "--k-w", "1.2", "--m-max", "1e-3", "--knowledge-deg", "0.01", "--period-s", "0.2", "--delay-s", "0.1"]),
        (lambda: lyra.bounds([2.0, 3.0, 4.0], k_a=0.1, k_w=1.2, m_max=1e-3, arw_deg_rt_h=0.1, gyro_hz=50.0, period_s=0.1), ["bounds", "--inertia", "2,3,4", "--k-a", "0.1", "--k-w", "1.2", "--m-max", "1e-3", "--arw-deg-rt-h", "0.1", "--gyro-hz", "50", "--period-s", "0.1"]),
        (lambda: lyra.design([2.0, 3.0, 4.0], m_max=1e-3, attitude_rad=1e-3, rate_rad_s=1e-3), ["design", "--inertia", "2,3,4", "--m-max", "1e-3", "--attitude-rad", "1e-3", "--rate-rad-s", "1e-3"]),
        (lambda: lyra.design([2.0, 3.0, 4.0], m_max=1e-4, attitude_rad=1e-3, rate_rad_s=2e-4, period_s=0.2, delay_s=0.1), ["design", "--inertia", "2,3,4", "--m-max", "1e-4", "--attitude-rad", "1e-3", "--rate-rad-s", "2e-4", "--period-s", "0.2", "--delay-s", "0.1"]),
        (lambda: lyra.design([2.0, 3.0, 4.0], m_max=1e-4, attitude_rad=1e-3, rate_rad_s=2e-4, period_s=0.2, knowledge_deg=0.00573, arw_deg_rt_h=0.0034, gyro_hz=20.0), ["design", "--inertia", "2,3,4", "--m-max", "1e-4", "--attitude-rad", "1e-3", "--rate-rad-s", "2e-4", "--period-s", "0.2", "--knowledge-deg", "0.00573", "--arw-deg-rt-h", "0.0034", "--gyro-hz", "20"]),
        (lambda: lyra.desat_solve(f=1.0, g=0.5, h=-0.3, theta_max_deg=20.0), ["desat", "solve", "--f", "1", "--g", "0.5", "--h", "-0.3", "--theta-max-deg", "20"]),
        # One disturbance bound for each axis, each axis held to its own.
        (lambda: lyra.bounds([2.0, 3.0, 4.0], k_a=0.1, k_w=1.2, m_max=[1e-4, 2e-4, 0.0], period_s=0.1), ["bounds", "--inertia", "2,3,4", "--k-a", "0.1", "--k-w", "1.2", "--m-max", "1e-4,2e-4,0", "--period-s", "0.1"]),
        (lambda: lyra.design([2.0, 3.0, 4.0], m_max=(5e-5, 5e-5, 5e-4), attitude_rad=1e-4, rate_rad_s=1e-3, period_s=0.05), ["design", "--inertia", "2,3,4", "--m-max", "5e-5,5e-5,5e-4", "--attitude-rad", "1e-4", "--rate-rad-s", "1e-3", "--period-s", "0.05"]),
    ],
)
def test_the_design_tools_answer_as_the_cli_prints(call, args):
    printed = subprocess.run([str(LYRA), *args], capture_output=True, text=True, check=True).stdout
    assert call() == json.loads(printed)


def test_a_bad_argument_names_itself():
    with pytest.raises(lyra.ArgumentError, match=r"k_w = -1 must be finite and positive"):
        lyra.bounds([1.0, 1.0, 1.0], k_a=1.0, k_w=-1.0, m_max=1e-3)
    with pytest.raises(lyra.ArgumentError, match=r"law = \"pid\""):
        lyra.bounds([1.0, 1.0, 1.0], law="pid", k_a=1.0, k_w=1.0, m_max=1e-3)
    with pytest.raises(lyra.ArgumentError, match=r"period_s = 5 s is not below .* the longest control period"):
        lyra.bounds([2.0, 3.0, 4.0], k_a=0.1, k_w=1.2, m_max=1e-3, period_s=5.0)
    with pytest.raises(lyra.ArgumentError, match=r"delay_s or gyro_hz needs period_s"):
        lyra.bounds([2.0, 3.0, 4.0], k_a=0.1, k_w=1.2, m_max=1e-3, delay_s=0.1)
    with pytest.raises(lyra.ArgumentError, match=r"on an estimate .* needs period_s"):
        lyra.design([2.0, 3.0, 4.0], m_max=1e-3, attitude_rad=1e-3, rate_rad_s=1e-3, knowledge_deg=0.01)
    with pytest.raises(lyra.ArgumentError, match=r"period_s = 5 s is too long .* a period under"):
        lyra.design([2.0, 3.0, 4.0], m_max=1e-3, attitude_rad=1e-3, rate_rad_s=1e-3, period_s=5.0)
    with pytest.raises(lyra.ArgumentError, match=r"^bias_deg_h = -0.5 must be finite and zero or more$"):
        lyra.bounds([2.0, 3.0, 4.0], k_a=0.1, k_w=1.2, m_max=1e-3, bias_deg_h=-0.5)
    with pytest.raises(lyra.ArgumentError, match=r"^theta_max_deg = 95 must be in \(0, 90\)$"):
        lyra.desat_solve(f=1.0, g=0.5, h=-0.3, theta_max_deg=95.0)
    with pytest.raises(lyra.ArgumentError, match=r"^m_max takes one bound for every axis, or three"):
        lyra.design([2.0, 3.0, 4.0], m_max=[1e-4, 1e-4], attitude_rad=1e-3, rate_rad_s=1e-3)
    with pytest.raises(TypeError, match=r"m_max must be a number or a sequence of numbers.*got str"):
        lyra.design([2.0, 3.0, 4.0], m_max="x", attitude_rad=1e-3, rate_rad_s=1e-3)
    # A delay of any length past the loop's margin: refused at once, naming the margin.
    with pytest.raises(lyra.ArgumentError, match=r"destabilises .*\(its delay margin is 5\.8"):
        lyra.bounds([2.0, 3.0, 4.0], law="mrp", k=0.05, p=0.5, m_max=1e-4, period_s=0.1, delay_s=1e9)
    with pytest.raises(lyra.ArgumentError, match=r"destabilises.* the longest delay any rate gain .* stands is"):
        lyra.design([2.0, 3.0, 4.0], m_max=1e-4, attitude_rad=1e-3, rate_rad_s=1e-3, period_s=0.1, delay_s=1e300)



def test_auto_gains_are_the_design_tools_gains():
    text = (SCENARIOS / "bounds_demo.toml").read_text()
    text = text.replace("duration = 600.0", "duration = 20.0").replace(
        "k_q = 0.4\nk_w = 1.2\n",
        'k_q = "auto"\nk_w = "auto"\nrequirement = { attitude_deg = 0.1, rate_deg_s = 0.05 }\n',
    )
    run = lyra.run(text)
    designed = run.summary["gain_design"]
    tool = lyra.design([2.0, 3.0, 4.0], m_max=5e-4, attitude_rad=math.radians(0.1), rate_rad_s=math.radians(0.05), period_s=0.05)
    assert designed["k_a"] == pytest.approx(tool["k_a"], rel=1e-12)
    assert designed["k_w"] == pytest.approx(tool["k_w"], rel=1e-12)
    assert max(designed["pointing_rad"]) <= math.radians(0.1)

CAMPAIGN = SCENARIOS / "campaigns" / "fmu_loop_mc.toml"


def test_campaign_rows_are_runs_csv_and_make_its_files():
    native = tempfile.mkdtemp()
    subprocess.run([str(LYRA), "campaign", str(CAMPAIGN), "--out", native, "--force"], check=True, capture_output=True)
    with open(os.path.join(native, "runs.csv")) as f:
        cli_text = f.read()
    with open(os.path.join(native, "report.json")) as f:
        cli_report = json.load(f)
    # Two parts, asked for out of order, make the whole campaign.
    rows = lyra.campaign(CAMPAIGN, runs=range(120, 200), threads=1) + lyra.campaign(CAMPAIGN, runs=list(range(120)))
    header = next(csv.reader(cli_text.splitlines()))
    assert list(rows[0]) == header
    by_index = {r["index"]: r for r in rows}
    for line in list(csv.DictReader(cli_text.splitlines())):
        row = by_index[int(line["index"])]
        for key in header:
            held, got = line[key], row[key]
            if isinstance(got, float):
                assert (math.isnan(got) and held == "NaN") or got == float(held), (key, held, got)
            else:
                assert str(got if got is not None else "") == held, (key, held, got)
    text, report = lyra.campaign_outputs(CAMPAIGN, rows, threads=2, wall_s=1.0)
    assert text == cli_text
    for key in ("wall_s", "runs_per_s", "threads"):
        report.pop(key), cli_report.pop(key)
    assert report == cli_report
    with pytest.raises(lyra.ArgumentError, match="run 7 of 200 is missing"):
        lyra.campaign_outputs(CAMPAIGN, [r for r in rows if r["index"] != 7], threads=1, wall_s=1.0)
    with pytest.raises(lyra.ArgumentError, match="run 200 is not in the campaign"):
        lyra.campaign(CAMPAIGN, runs=[200])


def test_a_campaign_too_large_to_hold_is_refused_before_it_runs(tmp_path):
    text = CAMPAIGN.read_text()
    huge = tmp_path / "huge.toml"
    line = next(i for i, l in enumerate(text.splitlines(), 1) if l.startswith("runs ="))
    huge.write_text(
        "\n".join("runs = 100000000000" if l.startswith("runs =") else l for l in text.splitlines())
        .replace('base = "', f'base = "{CAMPAIGN.parent}/')
    )
    needle = rf"huge.toml:{line}: runs: 100000000000 runs would make runs.csv about .* GiB"
    for call in (lyra.campaign_runs, lyra.campaign, lyra.campaign_columns):
        with pytest.raises(lyra.ArgumentError, match=needle):
            call(huge)


def test_endless_runs_or_rows_are_refused_at_the_first_past_the_campaign(tmp_path):
    """`runs` and `rows` are any iterables, read one item at a time: an endless one is refused
    at the first index past the campaign's runs, or at its first item more than it holds,
    instead of being read until memory runs out. In a child process with a time limit, so that
    a regression fails this test instead of taking the machine's memory."""
    spec = tmp_path / "mc.toml"
    spec.write_text(
        CAMPAIGN.read_text()
        .replace("runs = 200", "runs = 3")
        .replace('base = "', f'base = "{CAMPAIGN.parent}/')
    )
    calls = ["lyra.campaign(spec, runs=itertools.count(), threads=1)",
             "lyra.campaign_columns(spec, runs=range(10**12), threads=1)",
             "lyra.campaign(spec, runs=itertools.repeat(0), threads=1)",
             "lyra.campaign_outputs(spec, itertools.repeat(rows[0]), threads=1, wall_s=1.0)"]
    setup = f"spec = {str(spec)!r}\nrows = lyra.campaign(spec, threads=1)"
    counted, ranged, repeated, endless_rows = refusals_in_a_child(setup, calls, timeout=120)
    past = "runs: run 3 is not in the campaign, which has runs 0 to 2 (runs = 3)"
    assert counted == past and ranged == past, (counted, ranged)
    assert repeated == "runs: more indices than the campaign's 3 runs (an index asked twice)", repeated
    assert endless_rows == "rows: more than the campaign's 3 runs (an index twice, or beyond)", endless_rows


def test_campaign_columns_hold_the_rows_and_make_the_same_files():
    # A campaign that rejects some draws, so that rejected runs' columns are covered too: the
    # inertia dispersed by 3 kg·m² about [2, 3, 4] breaks the triangle inequality often.
    folder = tempfile.mkdtemp()
    spec = os.path.join(folder, "mc.toml")
    with open(CAMPAIGN) as f:
        text = f.read()
    base = os.path.abspath(os.path.join(os.path.dirname(CAMPAIGN), "../fmu_loop_mc_base.toml"))
    text = text.replace('base = "../fmu_loop_mc_base.toml"', f'base = "{base}"').replace("runs = 200", "runs = 40")
    text = text.replace('inertia_policy = "resample"', 'inertia_policy = "reject"').replace("sigma = 0.3", "sigma = 3.0")
    with open(spec, "w") as f:
        f.write(text)
    rows = lyra.campaign(spec, threads=1)
    assert 0 < sum(r["status"] == "rejected" for r in rows) < len(rows), "the draws should reject some runs"
    columns = lyra.campaign_columns(spec, runs=range(40), threads=1)
    assert list(columns) == list(rows[0])
    assert columns["index"].dtype == np.int64 and columns["redraws"].dtype == np.int64
    for key, column in columns.items():
        assert len(column) == len(rows), key
        for row, value in zip(rows, column):
            held = row[key]
            if key in ("index", "redraws", "status", "reason"):
                assert value == held, (key, value, held)
            elif held is None:  # a rejected run's metric
                assert math.isnan(value), (key, value)
            else:
                assert value == held or (math.isnan(value) and math.isnan(held)), (key, value, held)
    # Parts in columns, mixed with dicts and out of order, make the files the rows make.
    whole = lyra.campaign_outputs(spec, rows, threads=1, wall_s=1.0)
    parts = [lyra.campaign_columns(spec, runs=range(25, 40)), lyra.campaign_columns(spec, runs=range(5, 25))] + rows[:5]
    mixed = lyra.campaign_outputs(spec, parts, threads=1, wall_s=1.0)
    assert mixed[0] == whole[0] and mixed[1] == whole[1]
    broken = dict(columns, redraws=columns["redraws"][:-1])
    with pytest.raises(lyra.ArgumentError, match="columns differ in length"):
        lyra.campaign_outputs(spec, [broken], threads=1, wall_s=1.0)


def test_the_example_runs():
    out = tempfile.mkdtemp()
    done = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "python" / "quickstart.py"), "--out", out],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert os.path.getsize(os.path.join(out, "attitude_error.png")) > 10_000
    assert os.path.exists(os.path.join(out, "campaign_runs.csv"))
