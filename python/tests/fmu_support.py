"""What the FMU tests share: the plant's state, sensor and estimate variables with their
`timeseries.csv` columns, a co-simulation slave of a packaged FMU, and `lyra run`'s rows."""
import csv
import os
import subprocess
import tempfile

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from conftest import LYRA, ROOT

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
