"""target/fmu/LyraLoop.ssp, the loop as an SSP 1.0 system: valid against the SSP schema (fmpy's
reader validates), holding both FMUs with their connections and parameters, and reproducing
scenarios/fmu_loop.toml when its components are stepped in the order its connections give;
target/fmu/LyraLoopEstimated.ssp, the same loop on the plant's sensors and the controller's
MEKF, reproducing scenarios/fmu_loop_estimated.toml. fmpy's own SSP master cannot run them,
and this file shows why."""
import pathlib
import subprocess
import sys
import zipfile

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.ssp.ssd import read_ssd

from conftest import FMU_DIR
from test_container import container, loop_gap
from fmu_support import CSV_EST, CSV_STATE, EST, SENSORS, STATE, lyra_run

SSP = FMU_DIR / "LyraLoop.ssp"
SSP_ESTIMATED = FMU_DIR / "LyraLoopEstimated.ssp"


def read(path):
    assert path.exists(), f"{path} is missing: run `cargo xtask fmu` first"
    return read_ssd(str(path))  # validates SystemStructure.ssd against the SSP 1.0 schema


@pytest.fixture(scope="module")
def ssd():
    return read(SSP)


def test_ssp_holds_both_fmus_their_connections_and_parameters(ssd):
    components = {c.name: c for c in ssd.system.elements}
    assert set(components) == {"controller", "plant"}
    with zipfile.ZipFile(SSP) as z:
        names = set(z.namelist())
    for c in components.values():
        assert c.source in names
    links = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    expected = {("plant", n, "controller", n) for n in STATE + SENSORS}
    expected |= {("controller", f"hdot[{i}]", "plant", f"hdot[{i}]") for i in (1, 2, 3)}
    assert links == expected
    # Each component's parameters are bound to the start values of its model description.
    for c in components.values():
        md = read_model_description(str(FMU_DIR / c.source.split("/")[-1]))
        starts = {v.name: v for v in md.modelVariables if v.causality == "parameter"}
        bound = {p.name: p for b in c.parameterBindings for s in b.parameterValues for p in s.parameters}
        assert set(bound) == set(starts)
        for name, p in bound.items():
            v = starts[name]
            if v.type == "Enumeration":
                items = v.declaredType.items
                assert p.value == next(i.name for i in items if int(i.value) == int(v.start))
            else:
                assert float(p.value) == float(v.start), name


def apply_bindings(fmu, component, variables):
    for b in component.parameterBindings:
        for s in b.parameterValues:
            for p in s.parameters:
                v = variables[p.name]
                if v.type == "Real":
                    fmu.setReal([v.valueReference], [float(p.value)])
                elif v.type == "Integer":
                    fmu.setInteger([v.valueReference], [int(p.value)])
                else:
                    items = v.declaredType.items
                    fmu.setInteger([v.valueReference], [next(int(i.value) for i in items if i.name == p.value)])


@pytest.mark.parametrize("ssp, scenario, estimated", [
    (SSP, "fmu_loop.toml", False),
    (SSP_ESTIMATED, "fmu_loop_estimated.toml", True),
])
def test_ssp_components_stepped_in_connection_order_reproduce_their_scenario(ssp, scenario, estimated):
    """Everything about the loop comes from the SSP here: which FMUs, their parameters and the
    connections. The components are stepped one after the other, each after its inputs'
    sources (plant outputs → controller, then controller outputs → plant), the plant's outputs
    at t read first: the order §4.2.4 allows and the loop of the scenario. On the estimated
    system the controller's estimate is held to the run's too, and it is an estimate: it
    differs from the truth."""
    ssd = read(ssp)
    rows = lyra_run(scenario)
    unzipped = extract(str(ssp))
    slaves = {}
    for c in ssd.system.elements:
        path = f"{unzipped}/{c.source}"
        md = read_model_description(path)
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier, instanceName=c.name)
        variables = {v.name: v for v in md.modelVariables}
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        apply_bindings(fmu, c, variables)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        slaves[c.name] = (fmu, variables)
    components = {c.name: c for c in ssd.system.elements}

    def connector(element, name):
        return next(k for k in components[element].connectors if k.name == name)

    into = {}
    for c in ssd.system.connections:
        into.setdefault(c.endElement, []).append((c.startElement, c.startConnector, c.endConnector))
    # Topological order over the connections, the plant's outputs (its states) needing nothing.
    order = ["controller", "plant"]
    assert {src for src, _, _ in into["controller"]} == {"plant"}

    def transfer(target):
        fmu, tv = slaves[target]
        for src, out_name, in_name in into[target]:
            sfmu, sv = slaves[src]
            value = sfmu.getReal([sv[out_name].valueReference])
            fmu.setReal([tv[in_name].valueReference], value)

    plant, pv = slaves["plant"]
    controller, cv = slaves["controller"]
    worst, worst_estimate, knowledge_error, h = 0.0, 0.0, 0.0, 0.1
    for k, row in enumerate(rows):
        y = plant.getReal([pv[n].valueReference for n in STATE])
        worst = max(worst, max(abs(a - float(row[c])) for a, c in zip(y, CSV_STATE)))
        if k == len(rows) - 1:
            break
        for name in order:
            transfer(name)
            slaves[name][0].doStep(k * h, h)
            if name == "controller" and estimated:
                q_est = controller.getReal([cv[n].valueReference for n in EST])
                worst_estimate = max(worst_estimate, max(abs(a - float(row[c])) for a, c in zip(q_est, CSV_EST)))
                knowledge_error = max(knowledge_error, max(abs(a - float(row[c])) for a, c in zip(q_est, CSV_STATE)))
    assert connector("plant", "q[1]").kind == "output"
    assert len(rows) == 6001
    assert worst <= 1e-9, worst
    if estimated:
        assert worst_estimate <= 1e-9, worst_estimate
        # The tracker's 5 arcsec (2.4e-5 rad) and the 0.5 deg start error: far from the truth.
        assert knowledge_error > 1e-5, knowledge_error
    for fmu, _ in slaves.values():
        fmu.terminate()
        fmu.freeInstance()


@pytest.mark.parametrize("ssp, scenario", [(SSP, "fmu_loop.toml"), (SSP_ESTIMATED, "fmu_loop_estimated.toml")])
def test_fmpys_container_master_runs_the_ssp_system(ssp, scenario, tmp_path):
    """The system of the SSP run by a third-party master: fmpy's container FMU, built from the
    SSP alone (its components' FMUs, its connections in their order, its parameter bindings),
    simulated by fmpy, reproduces the SSP's scenario: on the estimated system, the plant's
    sensors and the controller's MEKF included."""
    ssd = read(ssp)
    unzipped = pathlib.Path(extract(str(ssp)))
    fmus = {c.name: unzipped / c.source for c in ssd.system.elements}
    connections = [(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections]
    enumerations = {}
    for c in ssd.system.elements:
        md = read_model_description(str(fmus[c.name]))
        enumerations[c.name] = {v.name: {i.name: int(i.value) for i in v.declaredType.items}
                                for v in md.modelVariables if v.type == "Enumeration"}
    parameters = []
    for c in ssd.system.elements:
        for b in c.parameterBindings:
            for s in b.parameterValues:
                for p in s.parameters:
                    items = enumerations[c.name].get(p.name)
                    parameters.append((c.name, p.name, items[p.value] if items else p.value))
    assert len(parameters) > 20
    gap = loop_gap(container(fmus, connections, parameters, tmp_path), scenario)
    assert gap <= 1e-9, gap
    # The bindings reach the components: the same system with the controller's k_q doubled
    # flies another slew.
    changed = [(c, n, 2 * float(v) if (c, n) == ("controller", "k_q") else v) for c, n, v in parameters]
    (tmp_path / "changed").mkdir()
    assert loop_gap(container(fmus, connections, changed, tmp_path / "changed"), scenario) > 1e-3


def test_fmpys_jacobi_ssp_master_cannot_run_the_loop():
    """fmpy's simulate_ssp starts every connector at 0 and steps all components before any
    value moves (a Jacobi master): the controller's first sample is q = 0, which it refuses by
    name, and the run stops with fmi2Error. Were it started, each command would also reach the
    plant one period late. Run in a fresh interpreter: fmpy routes every FMU's log through one
    process-wide C shim, which an earlier test's custom logger can leave dangling."""
    script = (
        "import sys\n"
        "from fmpy.fmi1 import FMICallException\n"
        "from fmpy.ssp.simulation import simulate_ssp\n"
        "try:\n"
        f"    simulate_ssp({str(SSP)!r}, stop_time=1.0, step_size=0.1)\n"
        "except FMICallException as e:\n"
        "    print('status', e.status)\n"
        "    sys.exit(0)\n"
        "sys.exit(1)\n"
    )
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    log = r.stdout + r.stderr
    assert r.returncode == 0, log
    assert "status 3" in log, log
    assert "q = [0.0, 0.0, 0.0, 0.0] has zero norm" in log, log
