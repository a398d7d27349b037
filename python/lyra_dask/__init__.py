"""Run a lyra campaign on a Dask cluster: lyra draws the runs (`lyra campaign --plan-only`),
and each run executes the lyra FMUs (LyraController + LyraPlant, coupled by a small master
loop) on a Dask worker. The per-run metrics are the native campaign's, from the FMUs' outputs.
"""

from .campaign import METRICS, run_campaign, run_fmu_loop

__all__ = ["METRICS", "run_campaign", "run_fmu_loop"]
