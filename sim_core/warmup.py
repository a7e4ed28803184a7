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


def warm_up() -> float:
    """Fly the short runs; returns the wall time it took (s)."""
    from sim_core.batch import run_batch
    from sim_core.hybrid_fan import fly_hybrid_fan
    from sim_core.scenario import load_scenario
    from sim_core.studies.fan_runs import fly_scenarios

    t0 = time.perf_counter()
    hybrid = dataclasses.replace(load_scenario("nominal"), tf_s=1.0)
    digital = dataclasses.replace(load_scenario("nominal_3dof"), tf_s=1.0)
    run_batch(hybrid)
    run_batch(digital)
    fly_hybrid_fan([hybrid, hybrid])
    fly_scenarios([digital, digital])
    return time.perf_counter() - t0


if __name__ == "__main__":
    print(f"kernels compiled or loaded from the cache in {warm_up():.1f} s")
