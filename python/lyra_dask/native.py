"""The native route of a lyra campaign on Dask: each task is a chunk of run indices, and the
worker runs it with `lyra.campaign_columns(spec, runs=chunk, threads=1)`, lyra's own core at
native speed, and sends its rows back by column (a few numpy arrays, which pickle far faster
than a dict per run). A run depends on the campaign's seed and its index only, so any chunking, any worker
and any retry give the same rows; `lyra.campaign_outputs` then writes the same runs.csv and
report.json as `lyra campaign`.

Workers need the `lyra` package (pip install ./python/lyra-py) and the campaign's files at
the same paths (a shared file system, or the same checkout).
"""

import time


def run_chunk(spec, indices):
    """The runs `indices` of the campaign `spec` (a path), on one thread, by column."""
    import lyra

    return lyra.campaign_columns(spec, runs=indices, threads=1)


def chunks(runs, chunk):
    """Run indices 0..runs in consecutive lists of at most `chunk`."""
    return [list(range(i, min(i + chunk, runs))) for i in range(0, runs, chunk)]


def run_campaign(spec, client, chunk=None, on_submitted=None):
    """Run every run of the campaign `spec` on the Dask `client`, in chunks of `chunk` runs
    (default: about 64 chunks per worker, so that the last chunks balance the load). Dask
    retries the chunks of a worker that dies. `on_submitted(futures)` is called once the
    chunks are submitted (tests use it to kill a worker mid-campaign). Returns the parts in
    columns (`lyra.campaign_outputs` takes them as they are) and the seconds the runs took."""
    import lyra

    runs = lyra.campaign_runs(spec)
    workers = max(1, len(client.scheduler_info()["workers"]))
    if chunk is None:
        chunk = max(1, -(-runs // (64 * workers)))
    started = time.perf_counter()
    parts = chunks(runs, chunk)
    futures = client.map(run_chunk, [spec] * len(parts), parts, pure=False, retries=3)
    if on_submitted is not None:
        on_submitted(futures)
    parts = client.gather(futures)
    return parts, time.perf_counter() - started
