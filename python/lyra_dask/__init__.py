"""Run a lyra campaign on a Dask cluster.

The native route (the default) sends chunks of run indices to the workers, and each worker
runs its chunk with lyra's own core (`lyra.campaign`), so the results are `lyra campaign`'s.
The FMU route (`--fmu`) runs each run through the two FMUs coupled by a small master loop,
as the cross-check of the FMUs against the native loop.
"""

from .campaign import run_fmu_loop
from .campaign import run_campaign as run_fmu_campaign
from .native import chunks, run_chunk
from .native import run_campaign as run_native_campaign

__all__ = ["chunks", "run_chunk", "run_fmu_campaign", "run_fmu_loop", "run_native_campaign"]
