"""fmpy's own co-simulation of connected FMUs, its container FMU (fmpy.container_fmu), as a
generic master of the loop: the two FMI 2.0 FMUs as components, the plant's q, w, h connected
to the controller and its hdot back, and the container simulated by fmpy's simulate_fmu. Its
master steps every component, then runs the connections in their order: with the plant's
outputs sent first, the controller's hdot (direct feedthrough, from the inputs just set) is
the command for the next period, so the container flies the loop of scenarios/fmu_loop.toml.
At initialisation it runs the connections before the components leave initialization mode,
which the controller answers with the outputs its inputs give (ffi/tests/ffi/state_walk.rs)."""
import copy
import pathlib
import uuid

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.container_fmu.cli import create_container_fmu
from fmpy.container_fmu.config import Component, Configuration, Connection
from fmpy.model_description import CoSimulation, DefaultExperiment, ModelDescription, ModelVariable

from test_fmu import CSV_STATE, STATE, lyra_run


def container(controller_fmu, plant_fmu, directory):
    models = {name: read_model_description(path) for name, path in (("controller", controller_fmu), ("plant", plant_fmu))}
    variables = {name: {v.name: v for v in md.modelVariables} for name, md in models.items()}
    components = {name: Component(name=name, filename=pathlib.Path(path), modelDescription=models[name])
                  for name, path in (("controller", controller_fmu), ("plant", plant_fmu))}
    def real(component, name):
        # fmpy 0.3.32 writes an FMI 2.0 connector's type ("Real") into the container's
        # configuration, whose reader knows only the FMI 3.0 names: the same variable, named as
        # the container expects (it reads and writes it with fmi2GetReal / fmi2SetReal).
        v = copy.copy(variables[component][name])
        v.type = "Float64"
        return v

    # The plant's outputs first, then the controller's: see the module's description.
    connections = [Connection(components["plant"], [real("plant", n)], components["controller"], [real("controller", n)])
                   for n in STATE]
    connections += [Connection(components["controller"], [real("controller", f"hdot[{i}]")],
                               components["plant"], [real("plant", f"hdot[{i}]")]) for i in (1, 2, 3)]
    outputs = {n: ModelVariable(type="Real", variability="continuous", causality="output", initial="calculated", name=n)
               for n in STATE}
    description = ModelDescription(
        fmiVersion="2.0",
        modelName="LyraLoopContainer",
        instantiationToken="{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "lyra/LyraLoopContainer")) + "}",
        defaultExperiment=DefaultExperiment(stopTime="600", stepSize="0.1"),
        coSimulation=CoSimulation(fixedInternalStepSize=0.1),
        # fmpy's container reads its own time at value reference 0: time comes first.
        modelVariables=[ModelVariable(type="Real", variability="continuous", causality="independent", name="time")]
        + list(outputs.values()),
    )
    configuration = Configuration(
        parallelDoStep=False,
        modelDescription=description,
        components=[components["controller"], components["plant"]],
        connections=connections,
        variableMappings={v: [(components["plant"], variables["plant"][n])] for n, v in outputs.items()},
    )
    filename = directory / "LyraLoopContainer.fmu"
    create_container_fmu(configuration, directory / "unzipped", filename)
    return filename


def test_fmpys_container_master_reproduces_fmu_loop(controller_fmu, plant_fmu, tmp_path):
    rows = lyra_run("fmu_loop.toml")
    (tmp_path / "unzipped").mkdir()
    fmu = container(controller_fmu, plant_fmu, tmp_path)
    result = simulate_fmu(fmu, stop_time=600.0, output_interval=0.1, output=STATE)
    assert len(result) == len(rows) == 6001
    worst = 0.0
    for name, column in zip(STATE, CSV_STATE):
        expected = np.array([float(r[column]) for r in rows])
        worst = max(worst, np.abs(result[name] - expected).max())
    assert worst <= 1e-9, worst
    # The loop did something: the slew from 90° ends near the reference.
    assert float(rows[0]["err_angle"]) > 1.5 and float(rows[-1]["err_angle"]) < 1e-3
