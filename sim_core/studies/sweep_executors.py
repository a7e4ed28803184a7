"""Where a sweep's runs fly: one run or a chunk of runs in a worker (a chunk's 3dof runs as
fans), and the three executors that hand out chunks - this process, a process pool
(``concurrent.futures.ProcessPoolExecutor``) or an existing Dask distributed cluster. Each
yields (run_id, results row, telemetry rows or None, summary) as runs finish."""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

from sim_core.scenario import scenario_from_dict
from sim_core.studies.sweep_results import fan_result_row, result_row
from sim_core.studies.sweep_spec import SweepError

# the most runs sent to a worker at once: a chunk's 3dof runs fly as one vectorized fan, whose
# cost per run falls with its width (per run: 0.9 ms at 12 runs, 0.3 ms at 128, 0.2 ms at 512)
FAN_CHUNK = 256


def _scenario_of(run_id, doc_or_scenario):
    """A work item's scenario: given validated (a Run's), or validated here from its document."""
    if isinstance(doc_or_scenario, dict):
        return scenario_from_dict(doc_or_scenario, name=doc_or_scenario.get("title", f"run{run_id}"))
    return doc_or_scenario


def fly_run(run_id: int, doc, keep_rows: bool = False):
    """Worker entry: (run_id, output dict, telemetry rows or None, summary) of one run, given
    its scenario document or its validated Scenario. Calls run_batch; pure apart from numba's
    cache, so any process gives the same row."""
    from sim_core.batch import run_batch

    scenario = _scenario_of(run_id, doc)
    result = run_batch(scenario)
    return run_id, result_row(scenario, result), (result.rows if keep_rows else None), result.summary


def fly_chunk(items, keep_rows=False):
    """Worker entry for a chunk of (run_id, scenario document or Scenario) items; returns fly_run's
    tuples in the items' order (the benchmarks fly through it, as the sweep does). Without telemetry, the 3dof runs without events fly in
    fans (sim_core.digital.fan: one vectorized flight for all the runs sharing frame, stops and
    vehicle); the others, and every run when telemetry is kept, fly one by one in run_batch.
    The results are the same either way to within 1e-9 (tests/digital/test_fan.py and
    tests/studies/test_sweep.py::test_rows_flown_with_telemetry_agree_with_the_fan_rows)."""
    if keep_rows:
        return [fly_run(i, d, keep_rows) for i, d in items]
    from sim_core.studies.fan_runs import fan_key, fly_scenarios

    out = {}
    groups = {}
    for i, d in items:
        scenario = _scenario_of(i, d)
        key = fan_key(scenario)
        if key is None:
            out[i] = fly_run(i, scenario)
        else:
            groups.setdefault(key, []).append((i, scenario))
    for group in groups.values():
        wall0 = time.perf_counter()
        ends = fly_scenarios([sc for _, sc in group])
        wall_s = (time.perf_counter() - wall0) / len(group)
        for (i, scenario), end in zip(group, ends):
            row = fan_result_row(scenario, end)
            summary = {"scenario": scenario.name, "model": scenario.model, "engine": "fan",
                       "end_reason": row["end_reason"], "end_time_s": row["end_time_s"], "wall_time_s": wall_s}
            out[i] = (i, row, None, summary)
    return [out[i] for i, _ in items]



def _chunks(items, size):
    for i in range(0, len(items), size):
        yield items[i:i + size]


def _iter_process_pool(work, keep_rows, workers, chunk):
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(fly_chunk, c, keep_rows) for c in _chunks(work, chunk)]
        try:
            for fut in as_completed(futures):
                yield from fut.result()
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise


def _iter_serial(work, keep_rows, chunk=FAN_CHUNK):
    for c in _chunks(work, chunk):
        yield from fly_chunk(c, keep_rows)


def require_dask():
    """dask.distributed, or a SweepError saying which extra to install (run_sweep asks before it
    writes anything)."""
    try:
        import dask.distributed
    except ImportError:
        raise SweepError("--scheduler: dask.distributed is not installed (pip install '.[dask]')") from None
    return dask.distributed


def _iter_dask(work, keep_rows, scheduler, chunk):
    distributed = require_dask()
    Client, dask_as_completed = distributed.Client, distributed.as_completed
    client = scheduler if not isinstance(scheduler, str) else Client(scheduler)
    try:
        futures = [client.submit(fly_chunk, c, keep_rows, pure=False) for c in _chunks(work, chunk)]
        try:
            for fut in dask_as_completed(futures):
                yield from fut.result()
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        if isinstance(scheduler, str):
            client.close()


def fly_all(work, keep_rows, *, workers=None, scheduler=None, serial=False, chunk=None):
    """fly_chunk's tuples of every (run_id, scenario) item of ``work``, as they finish: in this
    process (``serial``, or one worker), on the Dask ``scheduler`` (an address or a Client), or
    in a pool of ``workers`` processes (all cores by default)."""
    if workers is None:
        workers = os.cpu_count() or 1
    if chunk is None:
        # a few chunks per worker: small enough to balance, big enough that IPC is cheap
        chunk = max(1, min(FAN_CHUNK, len(work) // (4 * max(1, workers)) or 1))
    if serial or (scheduler is None and workers <= 1):
        return _iter_serial(work, keep_rows)
    if scheduler is not None:
        return _iter_dask(work, keep_rows, scheduler, chunk)
    return _iter_process_pool(work, keep_rows, workers, chunk)
