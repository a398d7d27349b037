"""Cross-checks of lyra's FMUs from fmpy: conformity, the coupled loop against `lyra run`,
Model Exchange under fmpy's CVode against lyra's own adaptive integrator, a recorded-input
replay, illegal call sequences and a forced panic."""
import csv
import ctypes
import os
import subprocess
import sys
import tempfile
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import GLIBC_FLOOR, LYRA, ROOT

# The 25 common and 9 co-simulation functions every FMI 2.0 CS tool binds.
FMI2_CS = """GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment
EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger GetBoolean
GetString SetReal SetInteger SetBoolean SetString GetFMUstate SetFMUstate FreeFMUstate
SerializedFMUstateSize SerializeFMUstate DeSerializeFMUstate GetDirectionalDerivative
SetRealInputDerivatives GetRealOutputDerivatives DoStep CancelStep GetStatus GetRealStatus
GetIntegerStatus GetBooleanStatus GetStringStatus""".split()
FMI2_ME = """EnterEventMode NewDiscreteStates EnterContinuousTimeMode CompletedIntegratorStep SetTime
SetContinuousStates GetDerivatives GetEventIndicators GetContinuousStates
GetNominalsOfContinuousStates""".split()

STATE = ["q[1]", "q[2]", "q[3]", "q[4]", "w[1]", "w[2]", "w[3]", "h[1]", "h[2]", "h[3]"]
CSV_STATE = ["q_w", "q_x", "q_y", "q_z", "w_x", "w_y", "w_z", "h_x", "h_y", "h_z"]
# The plant's sensor outputs, which the controller takes on estimated knowledge: the gyro's
# sample and each of the three trackers' last sample.
# Tracker 1's variables are st_…, trackers 2 and 3's st2_… and st3_….
SENSORS = [f"gyro[{i}]" for i in (1, 2, 3)] + ["gyro_t"] + [
    name for t in ("st", "st2", "st3") for name in
    [f"{t}_valid"] + [f"{t}_q[{i}]" for i in (1, 2, 3, 4)] + [f"{t}_epoch", f"{t}_arrival"]
    + [f"{t}_R[{i}]" for i in range(1, 10)]]
# The controller's estimate, and the run's.
EST = [f"q_est[{i}]" for i in (1, 2, 3, 4)]
CSV_EST = ["q_est_w", "q_est_x", "q_est_y", "q_est_z"]


def slave(path, name):
    md = read_model_description(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return fmu, vr


def lyra_run(scenario):
    """The rows of `lyra run` on a shipped scenario's name, or on a path."""
    out = tempfile.mkdtemp()
    path = scenario if os.path.isabs(str(scenario)) else ROOT / "scenarios" / scenario
    subprocess.run([str(LYRA), "run", str(path), "--out", out], check=True, capture_output=True)
    with open(os.path.join(out, "timeseries.csv")) as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("name", ["LyraController", "LyraPlant"])
def test_fmpy_validate_is_clean(name, controller_fmu, plant_fmu):
    path = controller_fmu if name == "LyraController" else plant_fmu
    assert validate_fmu(path) == []


@pytest.mark.parametrize("name", ["LyraController", "LyraPlant"])
def test_fmutool_check_is_clean(name, controller_fmu, plant_fmu):
    path = controller_fmu if name == "LyraController" else plant_fmu
    fmutool = os.path.join(os.path.dirname(sys.executable), "fmutool")
    r = subprocess.run([fmutool, "-input", path, "-check"], capture_output=True, text=True)
    log = r.stdout + r.stderr
    assert r.returncode == 0, log
    assert "compliant with FMI-2.0" in log and "No semantic error" in log, log
    assert "ERROR" not in log, log


@pytest.mark.parametrize("name,me", [("LyraController", False), ("LyraPlant", True)])
def test_shared_library_exports_every_fmi2_symbol(name, me, controller_fmu, plant_fmu):
    path = controller_fmu if name == "LyraController" else plant_fmu
    with zipfile.ZipFile(path) as z:
        assert f"binaries/linux64/{name}.so" in z.namelist()
    lib = ctypes.CDLL(os.path.join(extract(path), "binaries", "linux64", f"{name}.so"))
    needed = FMI2_CS + (FMI2_ME if me else [])
    missing = [f for f in needed if not hasattr(lib, "fmi2" + f)]
    assert missing == []
    # The other direction, from the library's dynamic symbol table: nothing is exported under
    # an fmi2 name the standard does not declare (a misspelt function would be missing above
    # and extra here).
    so = os.path.join(extract(path), "binaries", "linux64", f"{name}.so")
    symbols = subprocess.run(["nm", "-D", "--defined-only", so], check=True, capture_output=True, text=True).stdout
    exported = {line.split()[-1] for line in symbols.splitlines() if line.split() and line.split()[-1].startswith("fmi2")}
    assert exported <= {"fmi2" + f for f in FMI2_CS + FMI2_ME}, sorted(exported)


@pytest.mark.parametrize("name", ["LyraController", "LyraPlant"])
def test_shipped_library_is_stripped_and_needs_no_newer_glibc_than_stated(name, controller_fmu, plant_fmu):
    """The .so in each FMU has no symbol table or debug sections (its exports are in the dynamic
    symbol table, checked above), and the newest glibc symbol version it binds to is at most
    the one README.md states: 2.34 for `cargo xtask fmu`, 2.17 for scripts/portable-fmus.sh."""
    path = controller_fmu if name == "LyraController" else plant_fmu
    so = os.path.join(extract(path), "binaries", "linux64", f"{name}.so")
    sections = subprocess.run(["readelf", "-S", "--wide", so], check=True, capture_output=True, text=True).stdout
    assert ".symtab" not in sections and ".debug_" not in sections
    dynamic = subprocess.run(["objdump", "-T", so], check=True, capture_output=True, text=True).stdout
    versions = {tuple(int(p) for p in v.split("_")[1].split(".")) for v in
                (w.strip("()") for w in dynamic.split()) if v.startswith("GLIBC_2")}
    assert max(versions) <= GLIBC_FLOOR, sorted(versions)


def test_coupled_fmus_reproduce_lyra_run_to_1e9(controller_fmu, plant_fmu):
    """Plant and controller, coupled by this master at 0.1 s with their default parameters, are
    the loop of scenarios/fmu_loop.toml."""
    rows = lyra_run("fmu_loop.toml")
    ctrl, cv = slave(controller_fmu, "controller")
    plant, pv = slave(plant_fmu, "plant")
    for f in (ctrl, plant):
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
    state_vr = [pv[n] for n in STATE]
    ctrl_in = [cv[n] for n in STATE]
    hdot_out = [cv[f"hdot[{i}]"] for i in (1, 2, 3)]
    hdot_in = [pv[f"hdot[{i}]"] for i in (1, 2, 3)]
    worst = 0.0
    h = 0.1
    for k, row in enumerate(rows):
        t = k * h
        assert abs(float(row["t"]) - t) < 1e-9
        y = plant.getReal(state_vr)
        worst = max(worst, max(abs(a - float(row[c])) for a, c in zip(y, CSV_STATE)))
        if k == len(rows) - 1:
            break
        # §4.2.4: outputs are read after a doStep, never between setting inputs and stepping.
        ctrl.setReal(ctrl_in, y)
        ctrl.doStep(t, h)
        plant.setReal(hdot_in, ctrl.getReal(hdot_out))
        plant.doStep(t, h)
    assert len(rows) == 6001
    assert worst <= 1e-9, worst
    # The run must have done something: it converges from 90 degrees.
    assert float(rows[0]["err_angle"]) > 1.5 and float(rows[-1]["err_angle"]) < 1e-3
    for f in (ctrl, plant):
        f.terminate()
        f.freeInstance()


def estimated_pair(controller_fmu, plant_fmu, q_est0, plant_parameters=()):
    """The two FMUs with the plant's sensors on and the controller on its MEKF, started from
    the estimate `q_est0`, the plant's parameters as given in (name, value) pairs (Integer for
    `trackers`), every other parameter at its start value, initialised."""
    ctrl, cv = slave(controller_fmu, "controller")
    plant, pv = slave(plant_fmu, "plant")
    for f in (ctrl, plant):
        f.instantiate()
        f.setupExperiment(startTime=0.0)
    plant.setInteger([pv["sensors"]], [1])
    for name, value in plant_parameters:
        if name == "trackers":
            plant.setInteger([pv[name]], [value])
        else:
            plant.setReal([pv[name]], [value])
    ctrl.setInteger([cv["knowledge"]], [1])
    ctrl.setReal([cv[f"q_est0[{i}]"] for i in (1, 2, 3, 4)], q_est0)
    for f in (plant, ctrl):
        f.enterInitializationMode()
        f.exitInitializationMode()
    return (ctrl, cv), (plant, pv)


def estimated_step(ctrl, cv, plant, pv, t, h=0.1):
    """One period of the estimated loop: the plant's state and samples to the controller, the
    controller stepped, its hdot to the plant, the plant stepped. Returns the estimate the law
    sampled on."""
    ctrl.setReal([cv[n] for n in STATE + SENSORS], plant.getReal([pv[n] for n in STATE + SENSORS]))
    ctrl.doStep(t, h)
    q_est = ctrl.getReal([cv[n] for n in EST])
    plant.setReal([pv[f"hdot[{i}]"] for i in (1, 2, 3)], ctrl.getReal([cv[f"hdot[{i}]"] for i in (1, 2, 3)]))
    plant.doStep(t, h)
    return q_est


def estimated_loop_along(rows, ctrl, cv, plant, pv, watch=()):
    """The estimated pair flown along `rows` (lyra run's, one every 0.1 s): the largest gap of
    the plant's state from the run's, of the controller's estimate from the run's, and of that
    estimate from the run's truth, and the plant outputs named in `watch` after each step."""
    worst = worst_estimate = knowledge_error = 0.0
    watched = []
    for k, row in enumerate(rows):
        y = plant.getReal([pv[n] for n in STATE])
        worst = max(worst, max(abs(a - float(row[c])) for a, c in zip(y, CSV_STATE)))
        if k == len(rows) - 1:
            break
        q_est = estimated_step(ctrl, cv, plant, pv, k * 0.1)
        worst_estimate = max(worst_estimate, max(abs(a - float(row[c])) for a, c in zip(q_est, CSV_EST)))
        knowledge_error = max(knowledge_error, max(abs(a - float(row[c])) for a, c in zip(q_est, CSV_STATE)))
        watched.append(plant.getReal([pv[n] for n in watch]))
    return worst, worst_estimate, knowledge_error, watched


def test_coupled_fmus_on_estimated_knowledge_reproduce_lyra_run_to_1e9(controller_fmu, plant_fmu):
    """The plant FMU's gyro and star tracker are the simulation's (the same seed gives the same
    samples), and the controller FMU's MEKF is the one `lyra run` flies: coupled at 0.1 s, they
    are scenarios/fmu_loop_estimated.toml, truth and estimate alike. The run's initial estimate
    (row 0's q_est, which its seed drew) starts the controller's."""
    rows = lyra_run("fmu_loop_estimated.toml")
    (ctrl, cv), (plant, pv) = estimated_pair(controller_fmu, plant_fmu, [float(rows[0][c]) for c in CSV_EST])
    worst, worst_estimate, knowledge_error, _ = estimated_loop_along(rows, ctrl, cv, plant, pv)
    print(f"estimated FMU loop against lyra run: state {worst:.2e}, estimate {worst_estimate:.2e}")
    assert len(rows) == 6001
    assert worst <= 1e-9, worst
    assert worst_estimate <= 1e-9, worst_estimate
    # An estimate, not the truth: it starts 0.5 deg (1σ) off and the tracker has 5 arcsec noise.
    assert knowledge_error > 1e-5, knowledge_error
    # The tracker's samples reached the filter: its 1σ fell from the prior's 0.5 deg (8.7e-3
    # rad) to within a few times the tracker's 5 arcsec (2.4e-5 rad).
    sigma = ctrl.getReal([cv[f"est_sigma[{i}]"] for i in (1, 2)])
    assert max(sigma) < 1e-4, sigma
    # Every sample taken, none refused: at 5 Hz, 0.05 s late, the samples arrive at 0.2 s,
    # 0.4 s, …; the controller's last step, at 599.9 s, has those up to 599.8 s: 2999.
    assert ctrl.getReal([cv["est_taken"], cv["est_refused"]]) == [2999.0, 0.0]
    for f in (ctrl, plant):
        f.terminate()
        f.freeInstance()


# Two more trackers for fmu_loop_estimated.toml, at their own rates and latencies (so their
# epochs fall between tracker 1's), the third blinded by a 20° cone about inertial x (the
# plant FMU's default cone direction and boresights: z, y, x). One list, written both as the
# scenario's [[star_tracker]] tables and as the plant FMU's parameters.
TRACKERS_2_3 = [
    {"prefix": "st2", "boresight": [0.0, 1.0, 0.0], "cross": 10.0, "about": 60.0, "rate": 4.0, "latency": 0.08, "cone_deg": None},
    {"prefix": "st3", "boresight": [1.0, 0.0, 0.0], "cross": 8.0, "about": 50.0, "rate": 2.0, "latency": 0.12, "cone_deg": 20.0},
]
MORE_TRACKERS = "".join(
    f"""
[[star_tracker]]
boresight = {t["boresight"]}
noise_cross_arcsec = {t["cross"]}
noise_about_arcsec = {t["about"]}
rate_hz = {t["rate"]}
latency_s = {t["latency"]}
""" + (f'exclusions = [{{ direction = [1.0, 0.0, 0.0], half_angle_deg = {t["cone_deg"]} }}]\n' if t["cone_deg"] else "")
    for t in TRACKERS_2_3)
ARCSEC = np.pi / 180 / 3600
MORE_TRACKER_PARAMETERS = [("trackers", 3)] + [
    (f'{t["prefix"]}_{name}', value) for t in TRACKERS_2_3 for name, value in [
        ("noise_cross", t["cross"] * ARCSEC), ("noise_about", t["about"] * ARCSEC),
        ("rate", t["rate"]), ("latency", t["latency"])]
    + ([("exclusion_half_angle", np.radians(t["cone_deg"]))] if t["cone_deg"] else [])]


def test_three_trackers_through_the_fmus_reproduce_lyra_run_to_1e9(controller_fmu, plant_fmu, tmp_path):
    """fmu_loop_estimated.toml with three star trackers (MORE_TRACKERS) flown by `lyra run`, and
    by the two FMUs with the plant's `trackers = 3` and the same parameters: state and estimate
    agree to 1e-9, so each tracker's samples reach the controller's filter as the run's reach
    its own."""
    scenario = tmp_path / "three_trackers.toml"
    scenario.write_text((ROOT / "scenarios" / "fmu_loop_estimated.toml").read_text() + MORE_TRACKERS)
    rows = lyra_run(scenario)
    (ctrl, cv), (plant, pv) = estimated_pair(
        controller_fmu, plant_fmu, [float(rows[0][c]) for c in CSV_EST], MORE_TRACKER_PARAMETERS)
    worst, worst_estimate, _, watched = estimated_loop_along(rows, ctrl, cv, plant, pv, ["st3_valid"])
    valid3 = [w[0] for w in watched]
    print(f"three-tracker FMU loop against lyra run: state {worst:.2e}, estimate {worst_estimate:.2e}")
    assert worst <= 1e-9, worst
    assert worst_estimate <= 1e-9, worst_estimate
    # Tracker 3's boresight, body x, starts 70.5° from inertial x (the initial attitude, 90°
    # about (1,1,1)/√3, turns it to (1/3, 0.911, −0.244)) and ends on it as the loop converges
    # to the identity: seen at first, blinded at the end.
    assert valid3[0] == 0.0 and 1.0 in valid3[:20] and valid3[-1] == 0.0
    # Samples arrive at k/rate; the controller's last step, at 599.9 s, has those up to
    # 599.9 s: 2999 of tracker 1 (5 Hz), 2399 of tracker 2 (4 Hz), and of tracker 3 (2 Hz, at
    # most 1199) those it took before the cone blinded it.
    taken, refused = ctrl.getReal([cv["est_taken"], cv["est_refused"]])
    assert refused == 0.0
    assert 2999 + 2399 < taken < 2999 + 2399 + 1199, taken
    for f in (ctrl, plant):
        f.terminate()
        f.freeInstance()


@pytest.mark.parametrize("trackers", [(), MORE_TRACKER_PARAMETERS], ids=["one_tracker", "three_trackers"])
def test_estimated_fmu_states_roll_back_the_sensors_and_the_filter(controller_fmu, plant_fmu, trackers):
    """An FMU state holds the plant's sensors (their noise streams, clock and samples in
    flight) and the controller's filter: after a rollback, in memory or through serialized
    bytes, both FMUs repeat the periods after it bit for bit. Saved at every period from 2.0 s
    to 3.0 s, two cycles of tracker 1 and one of tracker 3: some with a tracker sample in
    flight (with three trackers, tracker 2's of epoch 2.67 s arrives at 2.75 s), some with the
    gyro's last attitude or a sample's not exactly of unit norm, which a restore must keep as
    it is."""
    (ctrl, cv), (plant, pv) = estimated_pair(controller_fmu, plant_fmu, [1.0, 0.0, 0.0, 0.0], trackers)
    for k in range(20):
        estimated_step(ctrl, cv, plant, pv, k * 0.1)
    for save in range(20, 31):
        saved = [(f, f.getFMUstate()) for f in (ctrl, plant)]
        blobs = [f.serializeFMUstate(s) for f, s in saved]

        def fly():
            out = []
            for k in range(save, save + 10):
                out.append(estimated_step(ctrl, cv, plant, pv, k * 0.1) + plant.getReal([pv[n] for n in STATE + SENSORS]))
            return out

        first = fly()
        for f, s in saved:
            f.setFMUstate(s)
        assert fly() == first, f"rolled back to period {save}"

        def set_from_bytes():
            for (f, _), blob in zip(saved, blobs):
                restored = f.deSerializeFMUstate(blob)
                f.setFMUstate(restored)
                f.freeFMUstate(restored)

        set_from_bytes()
        assert fly() == first, f"deserialized at period {save}"
        # On to the next save point, from the state saved at this one.
        set_from_bytes()
        for f, s in saved:
            f.freeFMUstate(s)
        estimated_step(ctrl, cv, plant, pv, save * 0.1)
    for f in (ctrl, plant):
        f.terminate()
        f.freeInstance()


def test_estimated_controller_state_does_not_grow_with_the_run(controller_fmu, plant_fmu):
    """The controller's FMU state on estimated knowledge is the estimator's own numbers: its
    estimate, at most 64 kept gyro intervals (each an estimate of 1 + 4 + 3 + 36 values, its
    length and 3 readings: 47 values) and the samples in flight. Once the ring of intervals is
    full (6.4 s at the gyro's 10 Hz), a state serialized ten times later in the run is the same
    size, and each is below the 64 intervals' 47 values at 9 bytes each (a CBOR double) plus
    the variables and the rest: under 64 · 47 · 9 + 16 KiB."""
    (ctrl, cv), (plant, pv) = estimated_pair(controller_fmu, plant_fmu, [1.0, 0.0, 0.0, 0.0])
    sizes = {}
    for k in range(1000):
        estimated_step(ctrl, cv, plant, pv, k * 0.1)
        if k + 1 in (100, 1000):
            state = ctrl.getFMUstate()
            sizes[k + 1] = len(ctrl.serializeFMUstate(state))
            ctrl.freeFMUstate(state)
    print(f"controller FMU state on estimated knowledge: {sizes} bytes")
    assert abs(sizes[1000] - sizes[100]) <= 0.01 * sizes[100], sizes
    assert sizes[1000] < 64 * 47 * 9 + 16384, sizes
    for f in (ctrl, plant):
        f.terminate()
        f.freeInstance()


def test_plant_sensors_refuse_what_would_lose_samples(plant_fmu):
    """A step longer than the gyro's period would hold two gyro samples where the outputs
    keep one: refused by name, the instance left in the error state. Model Exchange has no
    steps to sample within, so a Model Exchange plant with its sensors on is refused."""
    plant, pv = slave(plant_fmu, "long_step")
    plant.instantiate()
    plant.setupExperiment(startTime=0.0)
    plant.setInteger([pv["sensors"]], [1])
    plant.enterInitializationMode()
    plant.exitInitializationMode()
    plant.doStep(0.0, 0.1)
    with pytest.raises(FMICallException):
        plant.doStep(0.1, 0.2)
    plant.freeInstance()
    md = read_model_description(plant_fmu)
    from fmpy.fmi2 import FMU2Model
    me = FMU2Model(guid=md.guid, unzipDirectory=extract(plant_fmu), modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    me.instantiate()
    me.setupExperiment(startTime=0.0)
    me.setInteger([pv["sensors"]], [1])
    me.enterInitializationMode()
    with pytest.raises(FMICallException):
        me.exitInitializationMode()
    me.freeInstance()


def coupled_run(controller_fmu, plant_fmu, name, samples, integers=None, reals=None):
    """The two FMUs coupled at 0.1 s as §4.2.4 allows: the plant's state set as the controller's
    inputs, the controller stepped, its hdot set on the plant, the plant stepped. `integers` and `reals` set plant parameters
    before initialisation. Returns the plant's state at each of `samples` instants."""
    ctrl, cv = slave(controller_fmu, "controller")
    plant, pv = slave(plant_fmu, name)
    for f in (ctrl, plant):
        f.instantiate()
        f.setupExperiment(startTime=0.0)
    for values, setter in ((integers or {}, plant.setInteger), (reals or {}, plant.setReal)):
        if values:
            setter([pv[n] for n in values], list(values.values()))
    for f in (ctrl, plant):
        f.enterInitializationMode()
        f.exitInitializationMode()
    state_vr = [pv[n] for n in STATE]
    out = []
    for k in range(samples):
        y = plant.getReal(state_vr)
        out.append(y)
        if k == samples - 1:
            break
        ctrl.setReal([cv[n] for n in STATE], y)
        ctrl.doStep(k * 0.1, 0.1)
        plant.setReal([pv[f"hdot[{i}]"] for i in (1, 2, 3)], ctrl.getReal([cv[f"hdot[{i}]"] for i in (1, 2, 3)]))
        plant.doStep(k * 0.1, 0.1)
    for f in (ctrl, plant):
        f.terminate()
        f.freeInstance()
    return out


def test_plant_fmu_swaps_to_rapier_with_one_parameter(controller_fmu, plant_fmu):
    """The same coupled loop with the plant FMU's `plant` parameter set to 1 (Rapier) instead of
    0 (analytic): fidelity changes, nothing else, and the two agree to 1e-3 over 60 s."""
    runs = {f: coupled_run(controller_fmu, plant_fmu, f"plant{f}", 601, {"plant": f}) for f in (0, 1)}
    worst = max(abs(a - b) for ya, yb in zip(runs[0], runs[1]) for a, b in zip(ya[:7], yb[:7]))
    moved = max(abs(a - b) for a, b in zip(runs[1][0][:4], runs[1][-1][:4]))
    assert moved > 0.1, moved
    assert worst < 1e-3, worst


def test_plant_fmu_rapier_mode_runs_the_scene_its_parameters_give(controller_fmu, plant_fmu):
    """The plant FMU's Rapier mode with its scene parameters set to scenarios/fmu_loop_rapier.toml's
    scene (wheels 0.2 m out on a spring-mounted platform), coupled to the controller FMU, is that
    scenario's `lyra run` to 1e-9; and the scene matters: the same loop on the default scene (wheels
    at the centre, rigid mount) departs from it by far more."""
    rows = lyra_run("fmu_loop_rapier.toml")
    assert len(rows) == 201
    scene = {"rapier_bus_mass": 100.0, "rapier_wheel_mass": 0.5, "rapier_platform_mass": 1.0,
             "rapier_platform_inertia": 0.01, "rapier_platform_position[3]": 0.2,
             "rapier_wheel_position[1,1]": 0.2, "rapier_wheel_position[2,2]": 0.2,
             "rapier_wheel_position[3,3]": 0.2}
    gaps = {}
    for name, reals, mount in (("scene", scene, 1), ("default", {}, 0)):
        out = coupled_run(controller_fmu, plant_fmu, f"plant_{name}", len(rows),
                          {"plant": 1, "rapier_mount": mount}, reals)
        gaps[name] = max(abs(a - float(row[c])) for y, row in zip(out, rows) for a, c in zip(y, CSV_STATE))
    assert gaps["scene"] <= 1e-9, gaps
    assert gaps["default"] > 1e3 * max(gaps["scene"], 1e-12), gaps


def test_model_exchange_under_cvode_matches_lyra_adaptive_integrator(plant_fmu):
    """A torque-driven run (held wheel torque and disturbance, tumbling start) of the plant as
    Model Exchange, integrated by fmpy's CVode, against the same plant as Co-Simulation
    integrated by lyra's Dormand-Prince 5(4)."""
    start = {"w0[1]": 0.05, "w0[2]": -0.1, "w0[3]": 0.02, "h0[3]": 0.4,
             "hdot[1]": 2e-3, "hdot[2]": -1e-3, "m_dist[3]": 5e-4}
    kw = dict(stop_time=300.0, output_interval=1.0, start_values=start, output=STATE)
    me = simulate_fmu(plant_fmu, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-12,
                      record_events=False, **kw)
    cs = simulate_fmu(plant_fmu, fmi_type="CoSimulation", stop_time=300.0, output_interval=1.0, output=STATE,
                      start_values={**start, "integrator": 1, "rtol": 1e-13})
    assert len(me) == len(cs) == 301
    diff = max(np.max(np.abs(me[n] - cs[n])) for n in STATE)
    assert diff <= 1e-7, diff
    # And the run moved: the body turned by more than a radian.
    assert abs(me["q[1]"][-1] - me["q[1]"][0]) > 0.1


def test_any_communication_step_is_integrated(plant_fmu):
    """canHandleVariableCommunicationStepSize is true, and means it: fmpy drives the plant at
    output intervals of 0.1, 0.05 and 0.07 s with dt = 0.1 s, each step cut into equal RK4 steps
    no longer than dt. Against a Dormand-Prince reference the 0.05 s run's error is at least 8
    times smaller than the 0.1 s run's (RK4 is fourth order: 16 for half the step)."""
    start = {"w0[1]": 0.05, "w0[2]": -0.1, "w0[3]": 0.02, "h0[3]": 0.4,
             "hdot[1]": 2e-3, "hdot[2]": -1e-3, "m_dist[3]": 5e-4}
    ref = simulate_fmu(plant_fmu, fmi_type="CoSimulation", stop_time=70.0, output_interval=0.01, output=STATE,
                       start_values={**start, "integrator": 1, "rtol": 1e-13})
    errors = {}
    for interval in (0.1, 0.05, 0.07):
        run = simulate_fmu(plant_fmu, fmi_type="CoSimulation", stop_time=70.0, output_interval=interval,
                           output=STATE, start_values=start)
        assert abs(run["time"][-1] - 70.0) < 1e-9
        at = np.rint(run["time"] / 0.01).astype(int)
        errors[interval] = max(np.max(np.abs(run[n] - ref[n][at])) for n in STATE)
    assert errors[0.05] * 8 <= errors[0.1], errors
    assert errors[0.07] < errors[0.1], errors


def test_default_experiment_tolerance_is_what_fmpy_integrates_with(plant_fmu):
    """modelDescription.xml declares DefaultExperiment tolerance = 1e-10, and fmpy's Model
    Exchange run with no tolerance given uses it: against the Co-Simulation reference its error
    is at least 100 times smaller than at fmpy's own fallback of 1e-5 (CVode's error scales
    with its tolerance, here by 1e5). The drift of |q| is the quaternion events' matter (the
    test above)."""
    md = read_model_description(plant_fmu)
    assert float(md.defaultExperiment.tolerance) == 1e-10
    start = {"w0[1]": 0.05, "w0[2]": -0.1, "w0[3]": 0.02, "h0[3]": 0.4,
             "hdot[1]": 2e-3, "hdot[2]": -1e-3, "m_dist[3]": 5e-4}
    kw = dict(stop_time=300.0, output_interval=1.0, start_values=start, output=STATE)
    cs = simulate_fmu(plant_fmu, fmi_type="CoSimulation", stop_time=300.0, output_interval=1.0, output=STATE,
                      start_values={**start, "integrator": 1, "rtol": 1e-13})
    errors = {}
    for label, extra in (("declared", {}), ("fallback", {"relative_tolerance": 1e-5})):
        # The output grid only, not the samples fmpy adds at the quaternion's step events.
        me = simulate_fmu(plant_fmu, fmi_type="ModelExchange", solver="CVode", record_events=False, **kw, **extra)
        errors[label] = max(np.max(np.abs(me[n] - cs[n])) for n in STATE)
    assert errors["declared"] * 100 <= errors["fallback"], errors


def test_model_exchange_keeps_the_quaternion_on_the_unit_sphere(plant_fmu):
    """The plant asks for a step event once |q| has drifted from 1 by more than 1e-9
    (fmi2CompletedIntegratorStep) and renormalises q there (fmi2NewDiscreteStates).

    Under fmpy's forward Euler, one step multiplies q by the quaternion (1, hω/2), so |q| grows
    by the factor sqrt(1 + h²|ω|²/4) and |q| - 1 can never exceed one step's growth, h²|ω|²/8
    (without the events it would add up over the 3000 steps, to about 3000 times as much). Under CVode at the declared
    tolerance the drift stays within the event threshold plus CVode's local error, which its
    error test keeps near rtol·|q| + atol = 2e-10 (a margin of 10 on that estimate)."""
    start = {"w0[1]": 0.05, "w0[2]": -0.1, "w0[3]": 0.02, "h0[3]": 0.4,
             "hdot[1]": 2e-3, "hdot[2]": -1e-3, "m_dist[3]": 5e-4}
    h = 0.1
    euler = simulate_fmu(plant_fmu, fmi_type="ModelExchange", solver="Euler", step_size=h, stop_time=300.0,
                         output_interval=h, start_values=start, output=STATE)
    norm = np.sqrt(sum(euler[f"q[{i}]"] ** 2 for i in (1, 2, 3, 4)))
    rate = np.sqrt(sum(euler[f"w[{i}]"] ** 2 for i in (1, 2, 3)))
    one_step = h**2 * np.max(rate) ** 2 / 8
    assert np.max(np.abs(norm - 1.0)) <= one_step * (1 + 1e-9), (np.max(np.abs(norm - 1.0)), one_step)
    cvode = simulate_fmu(plant_fmu, fmi_type="ModelExchange", solver="CVode", stop_time=300.0,
                         output_interval=1.0, start_values=start, output=STATE)
    norm = np.sqrt(sum(cvode[f"q[{i}]"] ** 2 for i in (1, 2, 3, 4)))
    assert np.max(np.abs(norm - 1.0)) <= 1e-9 + 10 * 2e-10, np.max(np.abs(norm - 1.0))
    # The body turned: the constraint is kept along a real motion.
    assert abs(cvode["q[1]"][-1] - cvode["q[1]"][0]) > 0.1


def test_simulate_fmu_replays_recorded_controller_inputs(controller_fmu):
    """fmpy drives the controller from the input table of a recorded `lyra run` and gets the
    recorded outputs back."""
    rows = lyra_run("fmu_loop.toml")[:600]
    names = STATE
    dtype = [("time", np.float64)] + [(n, np.float64) for n in names]
    table = np.array([tuple([float(r["t"])] + [float(r[c]) for c in CSV_STATE]) for r in rows], dtype=dtype)
    res = simulate_fmu(controller_fmu, stop_time=float(rows[-1]["t"]), output_interval=0.1, input=table,
                       output=["hdot[1]", "hdot[2]", "hdot[3]", "m_ctrl[1]", "m_ctrl[2]", "m_ctrl[3]", "V", "err_angle"])
    worst = 0.0
    for k, r in enumerate(rows[:-1]):
        # fmpy records after each step the outputs for the inputs applied at its start.
        got = res[k + 1] if abs(res["time"][k + 1] - float(r["t"]) - 0.1) < 1e-9 else None
        assert got is not None
        for out, col in [("hdot[1]", "hdot_x"), ("hdot[2]", "hdot_y"), ("hdot[3]", "hdot_z"),
                         ("m_ctrl[1]", "m_ctrl_x"), ("m_ctrl[2]", "m_ctrl_y"), ("m_ctrl[3]", "m_ctrl_z"),
                         ("V", "lyapunov"), ("err_angle", "err_angle")]:
            worst = max(worst, abs(got[out] - float(r[col])))
    assert worst <= 1e-12, worst


def test_illegal_call_sequences_raise_and_python_survives(controller_fmu):
    ctrl, cv = slave(controller_fmu, "illegal")
    ctrl.instantiate()
    with pytest.raises(FMICallException):
        ctrl.doStep(0.0, 0.1)  # before initialisation
    with pytest.raises(FMICallException):
        ctrl.exitInitializationMode()  # not in initialisation mode
    ctrl.setupExperiment(startTime=0.0)
    ctrl.enterInitializationMode()
    ctrl.exitInitializationMode()
    with pytest.raises(FMICallException):
        ctrl.setReal([cv["J[1,1]"]], [1.0])  # a fixed parameter after initialisation
    # Non-finite input: an error with a message, then usable again after reset.
    ctrl.reset()
    ctrl.setupExperiment(startTime=0.0)
    ctrl.enterInitializationMode()
    ctrl.exitInitializationMode()
    with pytest.raises(FMICallException):
        ctrl.setReal([cv["w[1]"]], [float("nan")])
    ctrl.reset()
    ctrl.setupExperiment(startTime=0.0)
    ctrl.enterInitializationMode()
    ctrl.exitInitializationMode()
    ctrl.setReal([cv["q[1]"], cv["q[2]"]], [0.9, 0.1])
    ctrl.doStep(0.0, 0.1)
    assert ctrl.getReal([cv["err_angle"]])[0] > 0.2
    ctrl.terminate()
    ctrl.freeInstance()


def test_fmu_state_rolls_back_a_step(plant_fmu):
    plant, pv = slave(plant_fmu, "rollback")
    plant.instantiate()
    plant.setupExperiment(startTime=0.0)
    plant.enterInitializationMode()
    plant.exitInitializationMode()
    plant.setReal([pv["hdot[1]"]], [0.01])
    plant.doStep(0.0, 0.1)
    saved = plant.getFMUstate()
    blob = plant.serializeFMUstate(saved)
    y0 = plant.getReal([pv[n] for n in STATE])
    plant.doStep(0.1, 0.1)
    y1 = plant.getReal([pv[n] for n in STATE])
    plant.setFMUstate(saved)
    assert plant.getReal([pv[n] for n in STATE]) == y0
    plant.doStep(0.1, 0.1)
    assert plant.getReal([pv[n] for n in STATE]) == y1
    restored = plant.deSerializeFMUstate(blob)
    plant.setFMUstate(restored)
    assert plant.getReal([pv[n] for n in STATE]) == y0
    plant.freeFMUstate(saved)
    plant.freeFMUstate(restored)
    plant.terminate()
    plant.freeInstance()


def recording_callbacks(messages):
    """fmi2 callbacks whose logger (behind fmpy's varargs proxy) records what the FMU says."""
    from ctypes import byref
    from fmpy.fmi2 import (calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)
    from fmpy.logging import addLoggerProxy

    def logger(env, name, status, category, message):
        messages.append((status, category.decode(), message.decode()))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(cb))
    return cb


def test_debug_logging_categories_and_safe_format(controller_fmu):
    messages = []
    cb = recording_callbacks(messages)
    ctrl, cv = slave(controller_fmu, "logging")
    ctrl.instantiate(callbacks=cb, loggingOn=True)
    ctrl.setDebugLogging(True, ["logCalls"])
    ctrl.setupExperiment(startTime=0.0)
    assert any(c == "logCalls" and "fmi2SetupExperiment" in m for _, c, m in messages), messages
    ctrl.setDebugLogging(False, [])
    messages.clear()
    ctrl.enterInitializationMode()
    assert not any(c == "logCalls" for _, c, m in messages), messages
    with pytest.raises(FMICallException):
        ctrl.setDebugLogging(True, ["noSuchCategory"])
    assert any(s == 3 and "unknown category noSuchCategory" in m for s, _, m in messages), messages
    # Errors are logged even with debug logging off, and name the call.
    with pytest.raises(FMICallException):
        ctrl.doStep(0.0, 0.1)
    assert any("fmi2DoStep: illegal call sequence" in m for _, _, m in messages), messages
    ctrl.freeInstance()
    # A host string full of format directives reaches the logger verbatim: the format is "%s".
    messages.clear()
    md = read_model_description(controller_fmu)
    bad = FMU2Slave(guid="{%s%n%s%d}", unzipDirectory=extract(controller_fmu),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad-guid")
    with pytest.raises(Exception):
        bad.instantiate(callbacks=cb)
    assert any("{%s%n%s%d} is not a lyra FMU" in m for _, _, m in messages), messages
