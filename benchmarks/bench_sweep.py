"""Benchmark of sweeps (issue 7): measures and prints, never asserts (a noisy 2-core box).

* 3dof footprint entries per second per core at DLT 1 s: the nominal entry (alpha 35 deg held)
  over a fan of banks, flown serially in this process by the sweep's worker function
  (``fly_chunk``: the runs of a chunk fly as one vectorized fan, sim_core.digital.fan, then one
  results row each), median of repeats; the fan kernel alone (``fly_fan``); and, for contrast,
  the runs one by one through ``run_batch`` (``fly_run``: what sweeps did before the fan, and
  still do when telemetry is kept).
* process-pool scaling: the same runs through ``ProcessPoolExecutor`` with 1 and 2 workers in
  chunks of 256 (the sweep's FAN_CHUNK), each pool warmed (numba cache loaded in every worker) before timing;
  speed-up = t1 / t2.
* full-hybrid runs per second (``nominal``, TRFCS automatic), serial.
* the factor against the seed's analog repetitive operation (seed 000: 80,000 x real time):
  simulated seconds flown per wall second, per core.
* ``--cold``: the fan's first-run cost in a fresh process with an empty numba cache (compile)
  and again on the filled cache (load).

Usage::

    /work/venv/bin/python benchmarks/bench_sweep.py [--runs 4000] [--repeats 5] [--hybrid 2] [--cold] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sim_core.studies.sweep import FAN_CHUNK, fly_chunk, fly_run, spec_from_dict  # noqa: E402

SEED_REPETITIVE_X = 80000.0
CHUNK = FAN_CHUNK


def footprint_work(n):
    banks = [-80.0 + 160.0 * i / max(n - 1, 1) for i in range(n)]
    spec = spec_from_dict({"base": "nominal_3dof", "kind": "footprint", "footprint": {"bank_deg": banks}})
    return [(r.run_id, r.scenario) for r in spec.runs]


def chunks(work, size=CHUNK):
    return [work[i:i + size] for i in range(0, len(work), size)]


def serial_fans(work):
    t0 = time.perf_counter()
    sim_s = 0.0
    for c in chunks(work):
        sim_s += sum(row["end_time_s"] for _, row, _, _ in fly_chunk(c, False))
    return time.perf_counter() - t0, sim_s


def serial_one_by_one(work):
    t0 = time.perf_counter()
    for i, sc in work:
        fly_run(i, sc)
    return time.perf_counter() - t0


def kernel_only(work):
    """fly_fan on ready arrays, chunk by chunk: the integration without setup or rows."""
    from sim_core.digital.fan import ALPHA_HELD, fly_fan, stack_runs
    from sim_core.geometry import great_circle_basis
    from sim_core.prepare import digital_setup

    total = 0.0
    for c in chunks(work):
        setups = [digital_setup(sc) for _, sc in c]
        sc0 = c[0][1]
        n = len(c)
        X, U, P = stack_runs(setups)
        basis = great_circle_basis(0.0, 0.0, 0.0)
        p0, d0 = np.tile(basis[0][:, None], n), np.tile(basis[1][:, None], n)
        out = (np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros((4, n)), np.zeros((4, n), np.int64), np.zeros(n))
        t0 = time.perf_counter()
        fly_fan(X, U, P, p0, d0, sc0.frame_ticks, sc0.end_tick, sc0.stop_altitude_ft, sc0.stop_velocity_fps,
                *setups[0].flight_tables()[:6], ALPHA_HELD, ALPHA_HELD, *out, 0)
        total += time.perf_counter() - t0
    return total


def pooled(work, workers):
    with ProcessPoolExecutor(max_workers=workers) as pool:
        list(pool.map(fly_chunk, [work[:2]] * workers, [False] * workers))  # warm every worker
        t0 = time.perf_counter()
        parts = chunks(work)
        list(pool.map(fly_chunk, parts, [False] * len(parts)))
        return time.perf_counter() - t0


_COLD_SNIPPET = """
import time
t0 = time.perf_counter()
from sim_core.studies.sweep import fly_chunk, spec_from_dict
spec = spec_from_dict({"base": "nominal_3dof", "kind": "footprint", "footprint": {"bank_deg": [0.0, 30.0]}})
fly_chunk([(r.run_id, r.scenario) for r in spec.runs], False)
print(time.perf_counter() - t0)
"""


def cold_and_warm_start():
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        run = [sys.executable, "-c", _COLD_SNIPPET]
        cold = float(subprocess.run(run, env=env, cwd=ROOT, capture_output=True, text=True, check=True).stdout)
        warm = float(subprocess.run(run, env=env, cwd=ROOT, capture_output=True, text=True, check=True).stdout)
    return cold, warm


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=4000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--hybrid", type=int, default=2)
    ap.add_argument("--one-by-one", type=int, default=100, help="runs flown one by one for contrast (0: skip)")
    ap.add_argument("--cold", action="store_true", help="also time the first run with an empty numba cache")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    work = footprint_work(args.runs)
    serial_fans(work[:3])  # numba cache load, vehicle cache
    fly_run(*work[0])
    res = {"cores": os.cpu_count(), "runs": args.runs, "chunk": CHUNK}

    walls, sims, kernels, singles = [], [], [], []
    for _ in range(args.repeats):  # interleaved, so the ratios compare like with like
        w, s = serial_fans(work)
        walls.append(w)
        sims.append(s)
        kernels.append(kernel_only(work))
        if args.one_by_one:
            singles.append(serial_one_by_one(work[:args.one_by_one]) / args.one_by_one)
    w, s, k = statistics.median(walls), statistics.median(sims), statistics.median(kernels)
    res["entries_per_s_per_core"] = args.runs / w
    res["entries_per_s_per_core_min_max"] = [args.runs / max(walls), args.runs / min(walls)]
    res["entries_per_s_per_core_kernel_only"] = args.runs / k
    res["mean_entry_sim_s"] = s / args.runs
    res["times_real_time_per_core"] = s / w
    res["factor_vs_seed_80000x"] = s / w / SEED_REPETITIVE_X
    print(f"3dof footprint, DLT 1 s, {args.runs} entries of mean {s / args.runs:.0f} simulated s, in fans of {CHUNK}:")
    print(f"  {res['entries_per_s_per_core']:,.0f} entries/s/core (median of {args.repeats}; "
          f"min {res['entries_per_s_per_core_min_max'][0]:,.0f}, max {res['entries_per_s_per_core_min_max'][1]:,.0f}; "
          f"goal >= 2,500); the fan kernel alone {res['entries_per_s_per_core_kernel_only']:,.0f}/s")
    print(f"  {res['times_real_time_per_core']:.3g} x real time per core = "
          f"{res['factor_vs_seed_80000x']:.1f} x the seed's 80,000 x analog repetitive operation")
    if singles:
        one = statistics.median(singles)
        res["entries_per_s_per_core_one_by_one"] = 1.0 / one
        print(f"  one by one through run_batch (telemetry kept, as before the fan): {1.0 / one:,.0f} entries/s/core; "
              f"the fan is {one * args.runs / w:.1f} x faster")

    t1s, t2s = [], []
    for _ in range(args.repeats):
        t1s.append(pooled(work, 1))
        t2s.append(pooled(work, 2))
    t1, t2 = statistics.median(t1s), statistics.median(t2s)
    res["pool_1_worker_runs_per_s"] = args.runs / t1
    res["pool_2_workers_runs_per_s"] = args.runs / t2
    res["pool_speedup_2_cores"] = t1 / t2
    res["pool_2_workers_over_serial"] = w / t2
    print(f"process pool: 1 worker {args.runs / t1:.0f} runs/s, 2 workers {args.runs / t2:.0f} runs/s, "
          f"speed-up {t1 / t2:.2f}x (goal >= 1.8x); 2 workers against the serial fans: {w / t2:.2f}x")

    if args.hybrid:
        from sim_core.batch import run_batch
        from sim_core.scenario import load_scenario

        sc = load_scenario("nominal")
        run_batch(sc)
        ts, sim = [], 0.0
        for _ in range(args.hybrid):
            t0 = time.perf_counter()
            r = run_batch(sc)
            ts.append(time.perf_counter() - t0)
            sim = r.summary["end_time_s"]
        th = statistics.median(ts)
        res["hybrid_runs_per_s"] = 1.0 / th
        res["hybrid_times_real_time"] = sim / th
        res["hybrid_factor_vs_seed_80000x"] = sim / th / SEED_REPETITIVE_X
        print(f"full hybrid (nominal, {sim:.0f} simulated s): {1.0 / th:.2f} runs/s, {sim / th:.0f} x real time "
              f"= {sim / th / SEED_REPETITIVE_X:.3f} x the seed's 80,000 x")
    if args.cold:
        cold, warm = cold_and_warm_start()
        res["first_fan_cold_s"], res["first_fan_warm_s"] = cold, warm
        print(f"first fan in a fresh process: {cold:.1f} s with an empty numba cache (compile), {warm:.2f} s warm")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2) + "\n")
    return res


if __name__ == "__main__":
    main()
