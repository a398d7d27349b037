"""Cross-checks of lyra's FMUs from fmpy: conformity, the coupled loop against `lyra run`,
Model Exchange under fmpy's CVode against lyra's own adaptive integrator, a recorded-input
replay, illegal call sequences and a forced panic. The loop on estimated knowledge is
`test_fmu_estimated.py`'s."""
import ctypes
import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import GLIBC_FLOOR
from fmu_support import CSV_STATE, STATE, lyra_run, slave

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


# fmpy's varargs logger proxy keeps one logger for the whole process: the one given to its
# last `addLoggerProxy`, which its default callbacks (every other test's instances) call too.
# Kept alive here, fmpy's own printing logger is what the recording fixture hands back.
_FMPY_LOGGER = None


@pytest.fixture
def recorded_messages():
    """fmi2 callbacks whose logger (behind fmpy's varargs proxy) records what the FMU says, and
    the list it records into. Afterwards the proxy's logger is fmpy's printing one again: left
    as this test's, freed with it, the next message any instance logs would call freed code."""
    global _FMPY_LOGGER
    from ctypes import byref
    from fmpy.fmi1 import printLogMessage
    from fmpy.fmi2 import (calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)
    from fmpy.logging import addLoggerProxy

    messages = []

    def logger(env, name, status, category, message):
        messages.append((status, category.decode(), message.decode()))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(cb))
    yield cb, messages
    if _FMPY_LOGGER is None:
        _FMPY_LOGGER = fmi2CallbackFunctions()
        _FMPY_LOGGER.logger = fmi2CallbackLoggerTYPE(printLogMessage)
    addLoggerProxy(byref(_FMPY_LOGGER))


def test_debug_logging_categories_and_safe_format(controller_fmu, recorded_messages):
    cb, messages = recorded_messages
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
