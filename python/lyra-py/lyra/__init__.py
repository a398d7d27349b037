"""lyra: Lyapunov-based spacecraft attitude control (after Y. V. Mashtakov's dissertation).

The same core as the `lyra` command line, from Python; nothing here computes physics.

    import lyra
    run = lyra.run("scenarios/quaternion_179.toml")
    run.timeseries["err_angle"]      # numpy array, one value per recorded sample
    run.summary["final_err_angle_rad"]
    run.write("out/quaternion_179")  # the files `lyra run` writes

- `run(scenario)`: simulate a scenario (a path, TOML text or a dict) to its end.
- `bounds(...)`, `design(...)`, `desat_solve(...)`: the CLI's design tools, as dicts.
- `campaign(spec, runs=...)`: a campaign's runs, or a part of them, as `runs.csv` holds them
  (a dict per run); `campaign_columns(spec, runs=...)` gives the same by column (numpy
  arrays, for pandas); `campaign_outputs(spec, rows, ...)` makes `runs.csv` and `report.json`
  from rows or column parts made anywhere (python -m lyra_dask runs the parts on a Dask
  cluster).

Errors: `ScenarioError` (with `file`, `line`, `field`, `value`), `ArgumentError`,
`SimulationError`; all are ValueError or RuntimeError. The GIL is released while simulating,
so threads run simulations at once.
"""

from ._lyra import (
    DESAT_METRICS,
    METRICS,
    ArgumentError,
    InternalError,
    Run,
    ScenarioError,
    SimulationError,
    __version__,
    bounds,
    campaign,
    campaign_columns,
    campaign_outputs,
    campaign_runs,
    desat_solve,
    design,
    run,
)

__all__ = [
    "DESAT_METRICS",
    "METRICS",
    "ArgumentError",
    "InternalError",
    "Run",
    "ScenarioError",
    "SimulationError",
    "__version__",
    "bounds",
    "campaign",
    "campaign_columns",
    "campaign_outputs",
    "campaign_runs",
    "desat_solve",
    "design",
    "run",
]
