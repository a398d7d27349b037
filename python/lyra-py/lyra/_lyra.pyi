"""Type stubs of lyra's extension module (lyra._lyra); the docstrings are the module's."""

import os
from typing import Any, Callable, Iterable, Optional, Union

import numpy as np

__version__: str
METRICS: list[str]
"""A closed-loop campaign run's metric names, in runs.csv's order."""
DESAT_METRICS: list[str]
"""A desaturation campaign run's metric names, in runs.csv's order."""

Scenario = Union[str, "os.PathLike[str]", dict[str, Any]]
Progress = Optional[Callable[[float], None]]

class ScenarioError(ValueError):
    """A scenario or campaign is invalid; the attributes locate the fault."""

    file: str
    line: Optional[int]
    field: str
    value: Optional[str]
    reason: str

class ArgumentError(ValueError):
    """An argument is out of its domain."""

class SimulationError(RuntimeError):
    """A validated scenario stopped before its end."""

class InternalError(RuntimeError):
    """lyra's core failed where it should not have (a bug)."""

class Run:
    """A finished run."""

    @property
    def name(self) -> str: ...
    @property
    def columns(self) -> list[str]:
        """The column names of timeseries.csv, in its order."""
    @property
    def timeseries(self) -> dict[str, np.ndarray]:
        """Column name -> the recorded samples (float64), as timeseries.csv holds them."""
    @property
    def summary(self) -> dict[str, Any]:
        """summary.json's content (its plot list is empty until write)."""
    @property
    def plan(self) -> Optional[dict[str, Any]]:
        """A keep-out slew's plan and certificate, or None."""
    @property
    def violation(self) -> Optional[str]:
        """The guarantee the run broke, in lyra run's words, or None."""
    def write(self, dir: Union[str, "os.PathLike[str]"]) -> None:
        """Write lyra run's files into dir, all or nothing (OSError on failure)."""
    def to_pandas(self) -> Any:
        """The time series as a pandas DataFrame."""

def run(
    scenario: Scenario,
    *,
    base_dir: Optional[Union[str, "os.PathLike[str]"]] = None,
    progress: Progress = None,
    max_output: int = 1 << 30,
) -> Run:
    """Simulate a scenario (a path, TOML text or a dict) to its end, the GIL released. A run
    whose timeseries.csv would pass `max_output` bytes raises ScenarioError before it starts."""

def bounds(
    inertia: Iterable[float],
    *,
    m_max: Union[float, Iterable[float]],
    law: str = "dcm",
    k_a: Optional[float] = None,
    k_q: Optional[float] = None,
    k_w: Optional[float] = None,
    k: Optional[float] = None,
    p: Optional[float] = None,
    knowledge_deg: Optional[float] = None,
    bias_deg_h: Optional[float] = None,
    arw_deg_rt_h: Optional[float] = None,
    gyro_hz: Optional[float] = None,
    period_s: Optional[float] = None,
    delay_s: Optional[float] = None,
) -> dict[str, Any]:
    """Accuracy bounds under a bounded disturbance (sec. 1.5-1.6), as lyra bounds prints:
    m_max one bound for every axis or one for each; with knowledge errors, pointing_rad is the
    bound with the law acting on an estimate; with period_s (and delay_s), the sampled loop's."""

def design(
    inertia: Iterable[float],
    *,
    m_max: Union[float, Iterable[float]],
    attitude_rad: float,
    rate_rad_s: float,
    period_s: Optional[float] = None,
    delay_s: Optional[float] = None,
    knowledge_deg: Optional[float] = None,
    bias_deg_h: Optional[float] = None,
    arw_deg_rt_h: Optional[float] = None,
    gyro_hz: Optional[float] = None,
) -> dict[str, Any]:
    """The smallest gains for an accuracy requirement, as lyra design prints: each axis held
    to its own m_max when three are given; with period_s, gains that certify the sampled loop."""

def desat_solve(*, f: float, g: float, h: float, theta_max_deg: float) -> dict[str, Any]:
    """Both solutions of (4.9), as lyra desat solve prints."""

def campaign(
    spec: Union[str, "os.PathLike[str]"],
    runs: Optional[Iterable[int]] = None,
    *,
    threads: int = 0,
    progress: Progress = None,
) -> list[dict[str, Any]]:
    """A campaign's runs (or the runs asked for), one dict per run keyed by runs.csv's header."""

def campaign_columns(
    spec: Union[str, "os.PathLike[str]"],
    runs: Optional[Iterable[int]] = None,
    *,
    threads: int = 0,
    progress: Progress = None,
) -> dict[str, Union[np.ndarray, list[Any]]]:
    """The same runs as campaign(), by column: index and redraws as int64 arrays, drawn fields
    and metrics as float64 arrays (NaN where a run was rejected), status and reason as lists."""

def campaign_outputs(
    spec: Union[str, "os.PathLike[str]"],
    rows: Iterable[dict[str, Any]],
    # each item: a run's dict (campaign) or a part in columns (campaign_columns)
    *,
    threads: int,
    wall_s: float,
) -> tuple[str, dict[str, Any]]:
    """runs.csv's text and report.json's dict from every run's row, or from parts in columns."""

def campaign_runs(spec: Union[str, "os.PathLike[str]"]) -> int:
    """The number of runs the campaign holds."""
