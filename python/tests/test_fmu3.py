"""The FMI 3.0 FMUs (target/fmu/fmi3) from fmpy: conformity, the coupled loop of
scenarios/fmu_loop.toml through fmpy's FMI 3.0 slave class with array variables, Model Exchange
under fmpy's CVode against the co-simulation plant, and illegal calls that Python survives."""
import ctypes
import os
import subprocess
import sys

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import FMU_DIR
from test_fmu import CSV_STATE, lyra_run

FMI3_DIR = FMU_DIR / "fmi3"


def fmi3_path(name):
    path = FMI3_DIR / f"{name}.fmu"
    assert path.exists(), f"{path} is missing: run `cargo xtask fmu` first"
    return str(path)


def slave3(name, instance_name):
    path = fmi3_path(name)
    md = read_model_description(path)
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
    return fmu, {v.name: v for v in md.modelVariables}


@pytest.mark.parametrize("name", ["LyraController", "LyraPlant"])
def test_fmpy_validates_the_fmi3_fmus(name):
    assert validate_fmu(fmi3_path(name)) == []


@pytest.mark.parametrize("name", ["LyraController", "LyraPlant"])
def test_fmutool_check_of_the_fmi3_fmus_is_clean(name):
    fmutool = os.path.join(os.path.dirname(sys.executable), "fmutool")
    r = subprocess.run([fmutool, "-input", fmi3_path(name), "-check"], capture_output=True, text=True)
    log = r.stdout + r.stderr
    assert r.returncode == 0, log
    assert "compliant with FMI-3.0" in log and "No semantic error" in log, log
    assert "ERROR" not in log, log


def test_fmi3_description_has_arrays_time_and_enumerations():
    md = read_model_description(fmi3_path("LyraPlant"))
    assert md.fmiVersion == "3.0"
    by_name = {v.name: v for v in md.modelVariables}
    assert by_name["time"].causality == "independent" and by_name["time"].valueReference == 0
    # The state vector's arrays: q[4], w[3], h[3], and their derivatives point at them.
    for name, n in (("q", 4), ("w", 3), ("h", 3)):
        v = by_name[name]
        assert [int(d.start) for d in v.dimensions] == [n]
        assert by_name[f"der({name})"].derivative is v
    assert [int(d.start) for d in by_name["J"].dimensions] == [3, 3]
    assert by_name["integrator"].type == "Enumeration"
    # The plant's outputs depend on its states alone, and its sensors' samples on nothing the
    # master sets: no feedthrough from hdot.
    outputs = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    sensors = {"gyro", "gyro_t"} | {f"{p}_{n}" for p in ("st", "st2", "st3") for n in ("valid", "q", "epoch", "arrival", "R")}
    assert outputs == {"q": ["q"], "w": ["w"], "h": ["h"]} | {n: [] for n in sensors}
    assert len(md.derivatives) == 3


def test_coupled_fmi3_fmus_reproduce_lyra_run_to_1e9():
    """The loop of scenarios/fmu_loop.toml through FMI 3.0: arrays in and out (q, w, h as one
    variable each), the controller stepped before its output is read (§4.2)."""
    rows = lyra_run("fmu_loop.toml")
    ctrl, cv = slave3("LyraController", "controller")
    plant, pv = slave3("LyraPlant", "plant")
    for f in (ctrl, plant):
        f.instantiate()
        f.enterInitializationMode(startTime=0.0)
        f.exitInitializationMode()
    state = [pv[n].valueReference for n in ("q", "w", "h")]
    ctrl_in = [cv[n].valueReference for n in ("q", "w", "h")]
    hdot_out = [cv["hdot"].valueReference]
    hdot_in = [pv["hdot"].valueReference]
    worst, h = 0.0, 0.1
    for k, row in enumerate(rows):
        t = k * h
        y = plant.getFloat64(state, nValues=10)
        worst = max(worst, max(abs(a - float(row[c])) for a, c in zip(y, CSV_STATE)))
        if k == len(rows) - 1:
            break
        ctrl.setFloat64(ctrl_in, y)
        ctrl.doStep(t, h)
        plant.setFloat64(hdot_in, ctrl.getFloat64(hdot_out, nValues=3))
        plant.doStep(t, h)
    assert len(rows) == 6001
    assert worst <= 1e-9, worst
    assert float(rows[0]["err_angle"]) > 1.5 and float(rows[-1]["err_angle"]) < 1e-3
    for f in (ctrl, plant):
        f.terminate()
        f.freeInstance()


def test_fmi3_model_exchange_under_cvode_matches_the_co_simulation_plant():
    """fmpy's FMI 3.0 Model Exchange path (CVode at the declared tolerance) against the
    co-simulation plant's own integrator, from a tumbling start: two integrators, one model.
    Both hold |q| = 1 (the step event renormalises q in Model Exchange)."""
    start = {"w0": [0.05, -0.03, 0.02], "h0": [0.1, 0.0, -0.05]}
    common = dict(stop_time=60.0, output_interval=0.5, start_values=start, output=["q", "w", "h"])
    me = simulate_fmu(fmi3_path("LyraPlant"), fmi_type="ModelExchange", **common)
    cs = simulate_fmu(fmi3_path("LyraPlant"), fmi_type="CoSimulation", **common)
    q_me, q_cs = np.array([list(r) for r in me["q"]]), np.array([list(r) for r in cs["q"]])
    assert q_me.shape == q_cs.shape == (121, 4)
    gap = np.abs(q_me - q_cs).max()
    # The co-simulation side is RK4 at the plant's dt = 0.1 s: its global error over t is of
    # order t·|ω|·(|ω| dt)^4 (5.3e-9 here); CVode at the declared rtol 1e-10 is finer. The
    # bound allows ten times that estimate for RK4's unknown constant.
    w, dt, t = np.linalg.norm(start["w0"]), 0.1, 60.0
    estimate = t * w * (w * dt) ** 4
    assert gap <= 10 * estimate, (gap, estimate)
    assert np.abs(np.linalg.norm(q_me, axis=1) - 1.0).max() <= 1e-9
    # The body tumbles: q moves well away from its start.
    assert np.abs(q_cs[-1] - q_cs[0]).max() > 0.1


def test_fmi3_illegal_calls_return_errors_and_python_survives():
    ctrl, cv = slave3("LyraController", "controller")
    ctrl.instantiate()
    lib = ctrl.dll
    inst = ctrl.component
    # A step before initialisation: refused, and (FMI 3.0 §2.3) the instance is terminated,
    # from which only reset brings it back.
    flags = [ctypes.c_bool() for _ in range(3)]
    last = ctypes.c_double()
    status = lib.fmi3DoStep(inst, 0.0, 0.1, False, *(ctypes.byref(f) for f in flags), ctypes.byref(last))
    assert status == 3
    assert lib.fmi3EnterInitializationMode(inst, False, 0.0, 0.0, False, 0.0) == 3
    assert lib.fmi3Reset(inst) == 0
    assert lib.fmi3EnterInitializationMode(inst, False, 0.0, 0.0, False, 0.0) == 0
    # NULL values with n > 0, a count past the variables, and a wrong nValues are errors.
    vr = (ctypes.c_uint32 * 1)(cv["k_q"].valueReference)
    assert lib.fmi3GetFloat64(inst, vr, 1, None, 1) == 3
    lib.fmi3Reset(inst)
    out = (ctypes.c_double * 4)()
    q = (ctypes.c_uint32 * 1)(cv["q"].valueReference)
    assert lib.fmi3GetFloat64(inst, q, 1, out, 3) == 3
    lib.fmi3Reset(inst)
    assert lib.fmi3GetFloat64(inst, q, 1, out, 4) == 0
    assert list(out) == [float(s) for s in cv["q"].start.split()]
    ctrl.freeInstance()
