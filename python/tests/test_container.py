"""fmpy's own co-simulation of connected FMUs, its container FMU (fmpy.container_fmu), as a
generic master of the loop: the two FMI 2.0 FMUs as components, the plant's q, w, h connected
to the controller and its hdot back, and the container simulated by fmpy's simulate_fmu. Its
master steps every component, then runs the connections in their order: with the plant's
outputs sent first, the controller's hdot (direct feedthrough, from the inputs just set) is
the command for the next period, so the container flies the loop of scenarios/fmu_loop.toml.
At initialisation it runs the connections before the components leave initialization mode,
which the controller answers with the outputs its inputs give (ffi/tests/ffi/state_walk.rs).
test_ssp.py builds the same container from target/fmu/LyraLoop.ssp."""
import copy
import pathlib
import uuid

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.container_fmu.cli import create_container_fmu
from fmpy.container_fmu.config import Component, Configuration, Connection
from fmpy.model_description import CoSimulation, DefaultExperiment, ModelDescription, ModelVariable

from fmu_support import CSV_STATE, STATE, lyra_run


def container(fmus, connections, parameters, directory):
    """A container FMU of `fmus` (component name → FMU path), with `connections` (source
    component, variable, target component, variable, in the order the master runs them),
    `parameters` ((component, variable, value) set as the container's start values) and the
    plant's state as its outputs. Returns its path."""
    models = {name: read_model_description(str(path)) for name, path in fmus.items()}
    variables = {name: {v.name: v for v in md.modelVariables} for name, md in models.items()}
    components = {name: Component(name=name, filename=pathlib.Path(path), modelDescription=models[name])
                  for name, path in fmus.items()}

    def as_fmi3_type(v, fmi3_type):
        # fmpy 0.3.32 writes an FMI 2.0 variable's type ("Real", "Enumeration") into the
        # container's configuration, whose reader knows the FMI 3.0 names only: the same
        # variable, named as the container expects (it still calls fmi2GetReal and friends).
        v = copy.copy(v)
        v.type = fmi3_type
        return v

    links = [Connection(components[a], [as_fmi3_type(variables[a][x], "Float64")],
                        components[b], [as_fmi3_type(variables[b][y], "Float64")])
             for a, x, b, y in connections]
    mappings = {}
    for n in STATE:
        out = ModelVariable(type="Real", variability="continuous", causality="output", initial="calculated", name=n)
        mappings[out] = [(components["plant"], variables["plant"][n])]
    for component, name, value in parameters:
        v = variables[component][name]
        real = v.type == "Real"
        container_variable = ModelVariable(type="Real" if real else "Integer", variability=v.variability,
                                           causality="parameter", initial="exact",
                                           name=f"{component}.{name}", start=str(value))
        mappings[container_variable] = [(components[component], v if real else as_fmi3_type(v, "Integer"))]
    description = ModelDescription(
        fmiVersion="2.0",
        modelName="LyraLoopContainer",
        instantiationToken="{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "lyra/LyraLoopContainer")) + "}",
        defaultExperiment=DefaultExperiment(stopTime="600", stepSize="0.1"),
        coSimulation=CoSimulation(fixedInternalStepSize=0.1),
        # fmpy's container reads its own time at value reference 0: time comes first.
        modelVariables=[ModelVariable(type="Real", variability="continuous", causality="independent", name="time")]
        + list(mappings),
    )
    configuration = Configuration(
        parallelDoStep=False,
        modelDescription=description,
        components=list(components.values()),
        connections=links,
        variableMappings=mappings,
    )
    (directory / "unzipped").mkdir(exist_ok=True)
    filename = directory / "LyraLoopContainer.fmu"
    create_container_fmu(configuration, directory / "unzipped", filename)
    return filename


def loop_gap(fmu, scenario="fmu_loop.toml"):
    """The largest difference between the container's plant state and `lyra run` of
    `scenario` over its 6001 samples."""
    rows = lyra_run(scenario)
    result = simulate_fmu(fmu, stop_time=600.0, output_interval=0.1, output=STATE)
    assert len(result) == len(rows) == 6001
    # The loop did something: the slew from 90° ends near the reference.
    assert float(rows[0]["err_angle"]) > 1.5 and float(rows[-1]["err_angle"]) < 1e-3
    return max(np.abs(result[n] - np.array([float(r[c]) for r in rows])).max() for n, c in zip(STATE, CSV_STATE))


def test_fmpys_container_master_reproduces_fmu_loop(controller_fmu, plant_fmu, tmp_path):
    # The plant's outputs first, then the controller's: see the module's description.
    connections = [("plant", n, "controller", n) for n in STATE]
    connections += [("controller", f"hdot[{i}]", "plant", f"hdot[{i}]") for i in (1, 2, 3)]
    fmu = container({"controller": controller_fmu, "plant": plant_fmu}, connections, [], tmp_path)
    gap = loop_gap(fmu)
    print(f"fmpy's container against lyra run, fmu_loop.toml: {gap:.2e}")
    assert gap <= 1e-9, gap
