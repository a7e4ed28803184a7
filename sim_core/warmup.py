"""Compile the simulator's numba kernels into their on-disk cache, by flying a second of each
kind of run: the hybrid machine one run alone and in a fan, the 3dof digital section alone and
in a fan. A later process (a server, a batch run, a sweep's workers) then loads the kernels
instead of compiling them.

    python -m sim_core.warmup

The test suite runs it once before its workers start (tests/conftest.py): two workers that
meet a cold cache at once would each compile the same kernels, and a server started meanwhile
waits for its own compile far longer than its start-up allowance.
"""

from __future__ import annotations

import dataclasses
import time


def _fly_short(kind: str) -> None:
    """One second of one kind of run (a worker's job: each kind compiles kernels of its own)."""
    from sim_core.batch import run_batch
    from sim_core.hybrid_fan import fly_hybrid_fan
    from sim_core.scenario import load_scenario
    from sim_core.studies.fan_runs import fly_scenarios

    hybrid = dataclasses.replace(load_scenario("nominal"), tf_s=1.0)
    digital = dataclasses.replace(load_scenario("nominal_3dof"), tf_s=1.0)
    if kind == "hybrid":
        run_batch(hybrid)
    elif kind == "hybrid fan":
        fly_hybrid_fan([hybrid, hybrid])
    else:
        run_batch(digital)
        fly_scenarios([digital, digital])


KINDS = ("hybrid", "hybrid fan", "3dof")


def warm_up(workers: int = 2) -> float:
    """Fly the short runs, the kinds in parallel processes (numba compiles on one core, and the
    kinds' kernels are mostly their own); returns the wall time it took (s)."""
    from concurrent.futures import ProcessPoolExecutor

    t0 = time.perf_counter()
    if workers <= 1:
        for kind in KINDS:
            _fly_short(kind)
    else:
        with ProcessPoolExecutor(workers) as pool:
            list(pool.map(_fly_short, KINDS))
    return time.perf_counter() - t0


if __name__ == "__main__":
    print(f"kernels compiled or loaded from the cache in {warm_up():.1f} s")
