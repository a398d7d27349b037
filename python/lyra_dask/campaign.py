"""The Dask side of a lyra campaign.

lyra owns the draws (one place: `src/campaign.rs`); this module only executes them. A run is a
dict from `fmu_plan.json`: the FMU parameters and inputs, the duration and the control period.
Workers receive the two FMUs as bytes, so nothing needs to be installed on a remote worker but
Python with fmpy and numpy.
"""

import hashlib
import math
import os
import tempfile


STATE = ["q[1]", "q[2]", "q[3]", "q[4]", "w[1]", "w[2]", "w[3]", "h[1]", "h[2]", "h[3]"]

# Per worker process: FMU digest -> (model description, unzip directory).
_UNPACKED = {}


def _unpacked(data):
    from fmpy import extract, read_model_description

    key = hashlib.sha256(data).hexdigest()
    if key not in _UNPACKED:
        path = os.path.join(tempfile.mkdtemp(prefix="lyra_fmu_"), key[:16] + ".fmu")
        with open(path, "wb") as f:
            f.write(data)
        _UNPACKED[key] = (read_model_description(path), extract(path))
    return _UNPACKED[key]


def _slave(data, name):
    from fmpy.fmi2 import FMU2Slave

    md, unzipped = _unpacked(data)
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipped,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    refs = {v.name: v.valueReference for v in md.modelVariables}
    return fmu, refs


def _set(fmu, refs, values):
    reals = {k: v for k, v in values.items() if not isinstance(v, int) or isinstance(v, bool)}
    ints = {k: v for k, v in values.items() if isinstance(v, int) and not isinstance(v, bool)}
    if reals:
        fmu.setReal([refs[k] for k in reals], [float(v) for v in reals.values()])
    if ints:
        fmu.setInteger([refs[k] for k in ints], list(ints.values()))


def _settling_time(t, err, threshold):
    """Time after which err stays below threshold (lyra's output::settling_time)."""
    last = None
    for k in range(len(err) - 1, -1, -1):
        if err[k] >= threshold:
            last = k
            break
    if last is None:
        return t[0]
    if last + 1 < len(t):
        return t[last + 1]
    return math.nan


def run_fmu_loop(run, controller_fmu, plant_fmu):
    """Execute one planned run through the FMUs and return its metrics (a dict keyed by the
    first six of lyra.METRICS,
    plus "run"). Rejected runs come back with status "rejected"."""
    if run.get("status") != "ok":
        return {"run": run["run"], "status": "rejected", "reason": run.get("reason", "")}
    ctrl, cv = _slave(controller_fmu, "controller")
    plant, pv = _slave(plant_fmu, "plant")
    for fmu, refs, params in ((ctrl, cv, run["controller"]), (plant, pv, run["plant"])):
        fmu.instantiate()
        _set(fmu, refs, params)
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
    inputs = run["inputs"]
    ctrl.setReal([cv[f"q_ref[{i}]"] for i in (1, 2, 3, 4)], inputs["q_ref"])
    plant.setReal([pv[f"m_dist[{i}]"] for i in (1, 2, 3)], inputs["m_dist"])
    state_out = [pv[n] for n in STATE]
    state_in = [cv[n] for n in STATE]
    outputs = [cv[n] for n in ("hdot[1]", "hdot[2]", "hdot[3]", "m_ctrl[1]", "m_ctrl[2]", "m_ctrl[3]", "err_angle")]
    hdot_in = [pv[f"hdot[{i}]"] for i in (1, 2, 3)]
    h = run["period"]
    n = int(round(run["duration"] / h))
    t, err, wheel, torque = [], [], [], []
    y = None
    for k in range(n + 1):
        tk = k * h
        # FMI 2.0 §4.2.4: outputs are read after a doStep. The controller samples y(tk) in its
        # step and holds the command over [tk, tk + h]; after the last sample it steps once
        # more, past the end, only to be read.
        y = plant.getReal(state_out)
        ctrl.setReal(state_in, y)
        ctrl.doStep(tk, h)
        out = ctrl.getReal(outputs)
        t.append(tk)
        err.append(out[6])
        wheel.append(max(abs(v) for v in y[7:10]))
        torque.append(math.sqrt(out[3] ** 2 + out[4] ** 2 + out[5] ** 2))
        if k == n:
            break
        plant.setReal(hdot_in, out[0:3])
        plant.doStep(tk, h)
    for fmu in (ctrl, plant):
        fmu.terminate()
        fmu.freeInstance()
    return {
        "run": run["run"],
        "status": "ok",
        "final_err_angle_rad": err[-1],
        "max_err_angle_rad": max(err),
        "final_rate_rad_s": math.sqrt(y[4] ** 2 + y[5] ** 2 + y[6] ** 2),
        "max_wheel_momentum": max(wheel),
        "max_requested_torque": max(torque),
        "settle_1deg_s": _settling_time(t, err, math.radians(1.0)),
    }


def run_campaign(plan, client, controller_fmu, plant_fmu):
    """Run every run of `plan` (the parsed fmu_plan.json) on the Dask `client`; the FMU paths
    are read here and shipped to the workers as bytes. Returns the results in run order."""
    with open(controller_fmu, "rb") as f:
        ctrl_bytes = f.read()
    with open(plant_fmu, "rb") as f:
        plant_bytes = f.read()
    ctrl_future, plant_future = client.scatter([ctrl_bytes, plant_bytes], broadcast=True)
    futures = client.map(
        run_fmu_loop,
        plan["runs"],
        controller_fmu=ctrl_future,
        plant_fmu=plant_future,
        pure=False,
    )
    return sorted(client.gather(futures), key=lambda r: r["run"])
