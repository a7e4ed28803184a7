"""The seed's TRFCS claims (seed 001, sections 1-3) as numbers measured on one entry's telemetry:
the climb after the first pull-out (skip), the angle-of-attack band and the pitch oscillation
after the first minute (smooth glide), the peaks and the end-of-entry miss. The tests, the
optimization study (sim_core/studies/optimize.py) and tools/trfcs_claims.py all judge an entry
with these functions, so a claim means the same number everywhere."""

from __future__ import annotations

import numpy as np

from sim_core import variables as C

# the pitch motion the glide claim speaks of: swings of alpha bigger than this, peak to peak
SWING_DEG = 5.0
# a trend of the schedule (alpha following alpha_ref(V) over minutes) is not an oscillation: a
# swing counts as pitch motion only if it takes less than this (the short period here is 5-20 s,
# the skip's phugoid 150-300 s)
SWING_MAX_S = 60.0
GLIDE_AFTER_S = 60.0


def rise_after_first_pullout_ft(rows) -> float:
    """Largest altitude gain after the first minimum of altitude (the first pull-out); 0 if the
    entry never pulls out."""
    h = rows[:, C.CH_H_FT]
    first_min = next((i for i in range(1, len(h) - 1) if h[i] <= h[i - 1] and h[i] < h[i + 1]), None)
    if first_min is None:
        return 0.0
    return float(np.max(h[first_min:]) - h[first_min])


def zigzag_turns(t, x, threshold):
    """Turning points (times, values) of x, each reversal bigger than threshold (a zig-zag
    filter: noise and ripples under the threshold are not turns)."""
    if len(x) == 0:
        return np.zeros(0), np.zeros(0)
    turns_t, turns_x = [t[0]], [x[0]]
    hi_i = lo_i = 0
    direction = 0
    for i in range(1, len(x)):
        if direction >= 0:
            if x[i] > x[hi_i]:
                hi_i = i
            if direction == 0 and x[i] < x[lo_i]:
                lo_i = i
            if x[hi_i] - x[i] > threshold and (direction == 1 or hi_i > lo_i):
                turns_t.append(t[hi_i]); turns_x.append(x[hi_i])
                direction, lo_i = -1, i
                continue
        if direction <= 0:
            if x[i] < x[lo_i]:
                lo_i = i
            if x[i] - x[lo_i] > threshold and (direction == -1 or lo_i > hi_i):
                turns_t.append(t[lo_i]); turns_x.append(x[lo_i])
                direction, hi_i = 1, i
    return np.array(turns_t), np.array(turns_x)


def longest_oscillation_swings(t, alpha_deg, threshold=SWING_DEG, max_swing_s=SWING_MAX_S) -> int:
    """The most consecutive swings of alpha, each more than ``threshold`` peak to peak and each
    shorter than ``max_swing_s``: a cycle is two swings, so "no oscillation lasting beyond two
    cycles" is a count of at most 4."""
    tt, _ = zigzag_turns(t, alpha_deg, threshold)
    best = run = 0
    for k in range(1, len(tt)):
        if tt[k] - tt[k - 1] < max_swing_s:
            run += 1
            best = max(best, run)
        else:
            run = 0
    return best


def entry_metrics(rows, summary) -> dict:
    """The claims' figures for one entry (telemetry rows and run_batch's summary)."""
    t = rows[:, C.CH_T_S]
    after = t > GLIDE_AFTER_S
    alpha = rows[after, C.CH_ALPHA_DEG]
    peaks = summary["peaks"]
    final = summary["final"]
    return {
        "end_reason": summary["end_reason"],
        "rise_ft": rise_after_first_pullout_ft(rows),
        "alpha_min_deg": float(alpha.min()) if len(alpha) else float("nan"),
        "alpha_max_deg": float(alpha.max()) if len(alpha) else float("nan"),
        "pitch_swings": longest_oscillation_swings(t[after], alpha),
        "peak_Ts_R": float(peaks["Ts_R"]["value"]),
        "peak_nz_g": float(peaks["nz_g"]["value"]),
        "peak_qbar_psf": float(peaks["qbar_psf"]["value"]),
        "final_rtg_nm": float(final["rtg_nm"]),
        "final_crtg_nm": float(final["crtg_nm"]),
        "miss_nm": float(np.hypot(final["rtg_nm"], final["crtg_nm"])),
        # signed along the track (rtg_nm is not): < 0 past the profile's end point, the target overflown
        "final_dr_err_nm": float(final["dr_err_nm"]),
        "end_v_fps": float(rows[-1, C.CH_V_FPS]),
        "end_h_ft": float(rows[-1, C.CH_H_FT]),
    }


def spread(values) -> float:
    """(max - min) / mean: the claim's measure of independence from the initial state."""
    v = np.asarray(values, dtype=float)
    return float(np.ptp(v) / v.mean())


def fly_metrics(doc_or_scenario) -> dict:
    """Worker entry: fly one scenario document (or validated Scenario) through run_batch and
    return its claims' figures (the telemetry stays in the worker)."""
    import time

    from sim_core.batch import run_batch
    from sim_core.scenario import scenario_from_dict

    scenario = scenario_from_dict(doc_or_scenario) if isinstance(doc_or_scenario, dict) else doc_or_scenario
    wall0 = time.perf_counter()
    result = run_batch(scenario)
    out = entry_metrics(result.rows, result.summary)
    out["wall_s"] = time.perf_counter() - wall0
    return out


def fly_metrics_many(docs) -> list:
    """Worker entry: fly_metrics of each scenario document (or validated Scenario), in order. The
    hybrid runs a hybrid fan can fly (no scripted events: sim_core.hybrid_fan.hybrid_fan_key) fly
    together in fans, every telemetry row kept for the claims' figures; the others one by one
    through run_batch. The figures are run_batch's to the bit (the fan's rows are its rows:
    tests/test_hybrid_fan.py, tests/studies/test_optimize.py). ``wall_s`` of a fan's run is the
    fan's wall time over its runs."""
    import time

    from sim_core.dos.modes import END_REASON_NAMES
    from sim_core.hybrid_fan import fly_hybrid_fan, hybrid_fan_key
    from sim_core.scenario import scenario_from_dict

    scenarios = [scenario_from_dict(d) if isinstance(d, dict) else d for d in docs]
    fan = [j for j, sc in enumerate(scenarios) if hybrid_fan_key(sc) is not None]
    out = [None if j in fan else fly_metrics(sc) for j, sc in enumerate(scenarios)]
    if fan:
        wall0 = time.perf_counter()
        ends = fly_hybrid_fan([scenarios[j] for j in fan], telemetry_every=1, telemetry_runs=range(len(fan)))
        wall_s = (time.perf_counter() - wall0) / len(fan)
        for j, end in zip(fan, ends):
            # what entry_metrics reads of run_batch's summary, from the fan's end
            summary = {"end_reason": END_REASON_NAMES[end.end_reason], "peaks": end.peaks,
                       "final": end.final_range_errors_nm}
            out[j] = entry_metrics(end.telemetry, summary)
            out[j]["wall_s"] = wall_s
    return out
