"""Benchmark of the hybrid fan (sim_core.hybrid_fan): the nominal automatic entry dispersed over
N runs (1 ms analog step, 1965 fidelity), flown through the fan and, in the same run, K of them
one by one through run_batch; the fan width's effect; cold (empty numba cache) and warm start
of a fresh process.

    python benchmarks/bench_hybrid_fan.py [--runs 64] [--one-by-one 4] [--widths 8,64] [--tf-s S] [--passes]

--tf-s shortens every run (default: the whole entry, to the end-of-entry speed). --passes also
times each pass of the fan alone on the N runs' state 100 s into the entry, and shows its share
of a simulated second (each pass times how often it runs in one). Runs/s/core
are one process on one core; the aggregate times real time on both cores assumes the two
cores scale linearly (the sweeps' process pool measured 1.85x on two: benchmarks/README.md).
Measures; asserts nothing. The last line reads
``hybrid fan: A runs/s/core; one by one: B runs/s/core; ratio R``.
"""

import argparse
import copy
import dataclasses
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sim_core.batch import run_batch  # noqa: E402
from sim_core.hybrid_fan import fly_hybrid_fan  # noqa: E402
from sim_core.scenario import ScenarioError, read_toml, resolve_scenario_path, scenario_from_dict  # noqa: E402

SEED_TIMES_REAL_TIME = 80_000.0  # seed 000: the hybrid's analog repetitive operation
# the Monte Carlo example's dispersions (assets/sweeps/monte_carlo_nominal.toml), 1 sigma
SIGMAS = {("initial", "flight_path_deg"): 0.05, ("initial", "velocity_fps"): 30.0, ("initial", "heading_deg"): 0.1,
          ("dispersion", "density_scale"): 0.05, ("dispersion", "cl_scale"): 0.03, ("dispersion", "cd_scale"): 0.03,
          ("dispersion", "tdot_sensor_bias_R_s"): 0.1}
DEFAULTS = {("dispersion", "density_scale"): 1.0, ("dispersion", "cl_scale"): 1.0, ("dispersion", "cd_scale"): 1.0,
            ("dispersion", "tdot_sensor_bias_R_s"): 0.0}

COLD_SNIPPET = ("import time, sys; t0 = time.perf_counter(); sys.path.insert(0, {root!r}); "
                "from sim_core.hybrid_fan import fly_hybrid_fan; from sim_core.scenario import load_scenario; "
                "import dataclasses; sc = load_scenario('nominal'); "
                "fly_hybrid_fan([dataclasses.replace(sc, tf_s=2.0)] * 2); print(time.perf_counter() - t0)")


def dispersed_scenarios(n, tf_s=None, seed=1965):
    base = read_toml(resolve_scenario_path("nominal"), "scenario", ScenarioError)
    rng = np.random.default_rng(seed)
    scenarios = []
    for i in range(n):
        doc = copy.deepcopy(base)
        doc.setdefault("run", {})["analog_step_s"] = 0.001
        doc["run"]["fidelity"] = "1965"
        if tf_s is not None:
            doc["run"]["tf_s"] = tf_s
        for (section, key), sigma in SIGMAS.items():
            centre = doc.get(section, {}).get(key, DEFAULTS.get((section, key), 0.0))
            doc.setdefault(section, {})[key] = float(centre + sigma * rng.standard_normal())
        scenarios.append(scenario_from_dict(doc, name=f"run{i}"))
    return scenarios


def fresh_process_start(cache_dir=None):
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run([sys.executable, "-c", COLD_SNIPPET.format(root=str(ROOT))], env=env, check=True,
                         capture_output=True, text=True, cwd=ROOT)
    return float(out.stdout.strip().splitlines()[-1])


def pass_profile(scenarios, reps=400):
    """Each pass of the fan's analog step and frame, timed alone on the runs' state 100 s into
    the entry; returns [(pass, seconds per simulated second)]."""
    import numba

    from sim_core import hybrid_fan as H
    from sim_core import machine_kernel as K
    from sim_core.dos.timing import TICKS_PER_S

    captured = {}
    original = H.fly_fan_kernel

    def capture(*args):
        captured["args"] = args
        return original(*args)

    H.fly_fan_kernel = capture
    try:
        H.fly_hybrid_fan([dataclasses.replace(sc, tf_s=100.0) for sc in scenarios])
    finally:
        H.fly_fan_kernel = original
    (tick, end_tick, mc, A, X, U, P, DWORK, DAUX, ROWS, LAST, PROF, T, p0, d0, run, h0, dh, cols, fg1_x, fg1_y, fg2_x,
     fg2_p, fg2_y, sched, ta, td, jm, jf) = captured["args"][:29]
    n = X.shape[0]
    (analog_ticks, frame_ticks, fg_ticks, telemetry_ticks, pwm_ticks, bits, howe, pipeline, h, pwm_period, min_pulse,
     _, _) = (int(mc[0]), int(mc[1]), int(mc[2]), int(mc[3]), int(mc[6]), int(mc[4]), mc[5] != 0, mc[10] != 0,
              mc[0] / TICKS_PER_S, mc[6], mc[7], 0, 0)
    fg_s = fg_ticks / TICKS_PER_S
    jet_table = np.zeros((H.N_JET_MASKS, 4))  # its values do not change the pass's time

    @numba.njit
    def time_pass(which, reps, A, X, U, P, DWORK, DAUX, ROWS, PROF):
        Yf, DY, DYP, W, F, FP, INP, AP, SV, DOS, Cf, OUT, DYNOW, ADA, ATT, LAW = H._views(A)
        for _ in range(reps):
            if which == 0:
                H._attitude_pass(n, A)
            elif which == 1:
                H._dos_pass(n, A, False, False, 17.0 * analog_ticks, pwm_period, min_pulse, howe, bits, pipeline, fg_s,
                            fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, jet_table)
            elif which == 2:
                half_codes = 2.0 ** (bits - 1) if bits > 0 else 1.0
                H._fg_segments_pass(n, A, howe, bits > 0, K.FS_ANGLE / half_codes, half_codes, fg_s, H.points_of(fg1_x[0]),
                                    H.curves_of(fg2_p[0]), H.curves_of(fg2_p[1]))
                H._fg_lookup_pass(n, A, fg1_y, fg2_y)
                H._fg_out_pass(n, A, pipeline, bits > 0, K.FS_COEFF / half_codes, half_codes)
                H._dos_pass(n, A, False, False, 17.0 * analog_ticks, pwm_period, min_pulse, howe, bits, pipeline, fg_s,
                            fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, jet_table)
            elif which == 3:
                H._dos_pass(n, A, False, True, 0.0, pwm_period, min_pulse, howe, bits, pipeline, fg_s,
                            fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, jet_table)
            elif which == 5:
                H._laws_pass(n, A)
            elif which == 6:
                H._trim_pass(n, A, ta, td)
            elif which == 7:
                H._controls_pass(n, A)
            elif which == 8:
                H._update_pass(n, A, False, h)
            else:
                for s in range(n):
                    if which == 9:
                        K.frame_words(s, 100.0, X[s], U[s], P[s], DWORK[s], DAUX[s], h0, dh, cols, fg2_x, fg2_p, fg2_y,
                                      PROF[s, 0], PROF[s, 1], PROF[s, 2], ROWS[s], Yf, W, INP, AP, sched, SV, bits)
                    elif which == 10:
                        K.telemetry_row(s, 1, ATT[0, s], Yf, W, F, FP, INP, AP, sched, ta, td, DOS, jm, jf, Cf, DYNOW,
                                        OUT, fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, ROWS[s], 2.0)
                    else:
                        K.frame_transfers(s, ATT[0, s], ATT[1, s], ATT[2, s], howe, bits, frame_ticks / TICKS_PER_S,
                                          DOS, X[s].copy(), U[s], P[s], h0, dh, cols, fg2_x, fg2_p, fg2_y, DWORK[s],
                                          DAUX[s])

    per_s = {"step": TICKS_PER_S / analog_ticks, "fg": TICKS_PER_S / fg_ticks, "pwm": TICKS_PER_S / pwm_ticks,
             "frame": TICKS_PER_S / frame_ticks, "telemetry": TICKS_PER_S / telemetry_ticks}
    passes = [("attitude (SIMD)", 0, "step"), ("dos: jets on, torque table (scalar)", 1, "step"),
              ("function generator (SIMD + lookups)", 2, "fg"), ("dos: + jet duty cycles (scalar)", 3, "pwm"),
              ("rates and laws (SIMD)", 5, "step"), ("trim (SIMD)", 6, "step"),
              ("controls (SIMD)", 7, "step"), ("AB2 update (SIMD)", 8, "step"), ("frame_words (scalar)", 9, "frame"),
              ("telemetry_row (scalar)", 10, "telemetry"), ("frame_transfers, RK4 (scalar)", 11, "frame")]
    times = {}
    for name, which, rate in passes:
        reps_k = reps if which < 9 else max(1, reps // 20)
        work = [a.copy() for a in (A, X, U, P, DWORK, DAUX, ROWS)] + [PROF]
        time_pass(which, 1, *work)
        t0 = time.perf_counter()
        time_pass(which, reps_k, *work)
        times[which] = (time.perf_counter() - t0) / reps_k
    base = times[1]
    out = []
    for name, which, rate in passes:
        t = times[which] - base if which in (2, 3) else times[which]
        out.append((name, max(t, 0.0) * per_s[rate]))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=64)
    ap.add_argument("--one-by-one", type=int, default=4, help="runs flown one by one through run_batch")
    ap.add_argument("--widths", default="8", help="extra fan widths to time (comma separated)")
    ap.add_argument("--tf-s", type=float, default=None, help="shorten every run to this final time")
    ap.add_argument("--no-cold", action="store_true", help="skip the fresh-process starts")
    ap.add_argument("--passes", action="store_true", help="time each pass of the fan alone")
    args = ap.parse_args()

    scenarios = dispersed_scenarios(args.runs, args.tf_s)
    if not args.no_cold:
        with tempfile.TemporaryDirectory() as cache:
            cold = fresh_process_start(cache)
            warm = fresh_process_start(cache)
        print(f"fresh process, first fan (2 runs of 2 s): cold {cold:.1f} s (empty numba cache), warm {warm:.1f} s")
    fly_hybrid_fan([dataclasses.replace(scenarios[0], tf_s=2.0)])  # compiled (or loaded) here, not timed
    run_batch(dataclasses.replace(scenarios[0], tf_s=2.0))
    if args.passes:
        profile = pass_profile(scenarios[:64])
        total = sum(t for _, t in profile)
        print(f"passes of a fan of {min(64, len(scenarios))}, alone, per simulated second: {total * 1e3:.1f} ms")
        for name, t in profile:
            print(f"  {name:36s} {t * 1e3:7.2f} ms  {100 * t / total:4.1f} %")

    t0 = time.perf_counter()
    ends = fly_hybrid_fan(scenarios)
    fan_s = time.perf_counter() - t0
    simulated_s = sum(end.end_time_s for end in ends)
    fan_rate = len(scenarios) / fan_s
    print(f"fan of {len(scenarios)}: {fan_s:.1f} s, {fan_rate:.3f} runs/s, {simulated_s / fan_s:,.0f}x real time "
          f"(mean run {simulated_s / len(ends):.0f} s simulated)")
    for width in (int(w) for w in args.widths.split(",") if w.strip()):
        group = scenarios[:width]
        t0 = time.perf_counter()
        fly_hybrid_fan(group)
        wall = time.perf_counter() - t0
        print(f"fan of {len(group)}: {len(group) / wall:.3f} runs/s")

    k = min(args.one_by_one, len(scenarios))
    t0 = time.perf_counter()
    for sc in scenarios[:k]:
        run_batch(sc)
    one_s = time.perf_counter() - t0
    one_rate = k / one_s
    print(f"one by one ({k} runs through run_batch): {one_s:.1f} s, {one_rate:.3f} runs/s")
    aggregate = 2 * simulated_s / fan_s
    print(f"aggregate on both cores (2 x one core): {aggregate:,.0f}x real time = "
          f"{aggregate / SEED_TIMES_REAL_TIME:.3f} x the seed's 80,000x")
    print(f"hybrid fan: {fan_rate:.3f} runs/s/core; one by one: {one_rate:.3f} runs/s/core; "
          f"ratio {fan_rate / one_rate:.2f}")


if __name__ == "__main__":
    main()
