"""The entry corridor of the TRFCS glider (seed 001, Figure 5's definitions), from 3-DOF flights
with the attitude held, flown as fans (sim_core/digital/fan.py):

- **recovery ceiling**: at each speed, the highest altitude with hdot = 0 from which the vehicle,
  at its maximum-lift attitude, pulls out of the fall without passing the temperature or load
  limit (bisection in altitude);
- **entry states at 400,000 ft** (flight-path angle x speed): *overshoot* - the state is above
  the corridor if even with the lift pointed down (the highest-drag attitude, bank 180 deg) the
  vehicle leaves the atmosphere (climbs back above the entry altitude) instead of being captured;
  *undershoot* - below the corridor if even the maximum-lift attitude passes the temperature limit
  or the load limit; "inside" otherwise;
- **footprint**: whether the target (the nominal scenario's) can be reached at all from the state:
  its range along the initial track lies between the shortest and the longest down range of
  the held attitudes (alpha ALPHAS x bank BANKS) that stay within the limits, and its cross range
  within the widest cross range they reach.

    python -m sim_core.studies.corridor [--out DIR]      (a table and corridor_states.png)
"""

from __future__ import annotations

import math
import tomllib

import numpy as np

from sim_core.scenario import resolve_scenario_path, scenario_from_dict
from sim_core.studies.sweep import fan_result_row, great_circle_ranges_nm
from sim_core.variables import BY_NAME

TS_LIMIT_R = BY_NAME["Ts_R"].limit_max
NZ_LIMIT_G = 2.5  # the load bound for the corridor
ALPHA_MAX_LIFT_DEG = 52.0  # C_L peaks near 52-55 deg (assets/vehicles/trfcs_glider.toml)
ALPHA_MAX_DRAG_DEG = 58.0  # the TRFCS's ceiling
ALPHAS = (18.0, 25.0, 35.0, 45.0, 52.0)
BANKS = (0.0, 20.0, 40.0, 60.0, -20.0, -40.0, -60.0)
GAMMAS = (-0.8, -1.0, -1.2, -1.4, -1.6, -1.8, -2.0)
SPEEDS = (23000.0, 23500.0, 24000.0, 24500.0)
ENTRY_ALT_FT = 400000.0


def _base():
    return tomllib.loads(resolve_scenario_path("nominal_3dof").read_text())


def _fly(docs):
    """Fly 3dof scenario documents as fans; results rows in order (peak_Ts_R, peak_nz_g, ...)."""
    from sim_core.studies.fan_runs import fan_key, fly_scenarios

    scenarios = [scenario_from_dict(d) for d in docs]
    groups = {}
    for i, sc in enumerate(scenarios):
        groups.setdefault(fan_key(sc), []).append(i)
    rows = [None] * len(scenarios)
    for idx in groups.values():
        for i, end in zip(idx, fly_scenarios([scenarios[i] for i in idx])):
            rows[i] = fan_result_row(scenarios[i], end)
    return rows


def _doc(h_ft, v_fps, gamma_deg, alpha_deg, bank_deg, heading_deg=0.0, tf_s=4000.0):
    d = _base()
    d["initial"].update(altitude_ft=h_ft, velocity_fps=v_fps, flight_path_deg=gamma_deg, alpha_deg=alpha_deg,
                        bank_deg=bank_deg, heading_deg=heading_deg)
    d["run"]["tf_s"] = tf_s
    return d


def _within_limits(row):
    return row["peak_Ts_R"] <= TS_LIMIT_R and row["peak_nz_g"] <= NZ_LIMIT_G


def recovery_ceiling_ft(speeds=(14000.0, 16000.0, 18000.0, 20000.0, 22000.0, 23000.0, 24000.0), lo=150000.0,
                        hi=400000.0, steps=10):
    """Per speed, the highest altitude (hdot = 0) from which a maximum-lift fall stays within the
    limits: all speeds bisected together, one fan per step."""
    lo_h = np.full(len(speeds), lo)
    hi_h = np.full(len(speeds), hi)
    for _ in range(steps):
        mid = 0.5 * (lo_h + hi_h)
        rows = _fly([_doc(h, v, 0.0, ALPHA_MAX_LIFT_DEG, 0.0, tf_s=900.0) for h, v in zip(mid, speeds)])
        ok = np.array([_within_limits(r) for r in rows])
        lo_h = np.where(ok, mid, lo_h)
        hi_h = np.where(ok, hi_h, mid)
    return dict(zip(speeds, lo_h))


def entry_states(gammas=GAMMAS, speeds=SPEEDS, heading_deg=0.0, target=None):
    """Per entry state at 400,000 ft: overshoot, undershoot, inside, and whether the target is in
    the footprint. ``target`` (lat, lon) defaults to the nominal scenario's."""
    if target is None:
        t = tomllib.loads(resolve_scenario_path("nominal").read_text())["target"]
        target = (t["latitude_deg"], t["longitude_deg"])
    states = [(g, v) for g in gammas for v in speeds]
    lift_down = _fly([_doc(ENTRY_ALT_FT, v, g, ALPHA_MAX_DRAG_DEG, 180.0, heading_deg, tf_s=1500.0) for g, v in states])
    max_lift = _fly([_doc(ENTRY_ALT_FT, v, g, ALPHA_MAX_LIFT_DEG, 0.0, heading_deg) for g, v in states])
    fp_docs = [_doc(ENTRY_ALT_FT, v, g, a, b, heading_deg) for g, v in states for a in ALPHAS for b in BANKS]
    fp = _fly(fp_docs)
    k = len(ALPHAS) * len(BANKS)
    re_ft = scenario_from_dict(_base()).earth.re_ft
    t_down, t_cross = great_circle_ranges_nm(0.0, 0.0, heading_deg, target[0], target[1], re_ft)
    out = []
    for i, (g, v) in enumerate(states):
        captured = lift_down[i]["end_reason"] != "tf" and lift_down[i]["end_h_ft"] < ENTRY_ALT_FT
        overshoot = not captured
        undershoot = not _within_limits(max_lift[i])
        ok = [r for r in fp[i * k:(i + 1) * k] if _within_limits(r) and r["end_reason"] != "tf"]
        downs = [r["downrange_nm"] for r in ok]
        crosses = [abs(r["crossrange_nm"]) for r in ok]
        reachable = bool(ok) and min(downs) <= t_down <= max(downs) and abs(t_cross) <= max(crosses)
        out.append({"gamma_deg": g, "v_fps": v, "heading_deg": heading_deg, "overshoot": overshoot,
                    "undershoot": undershoot, "inside": not overshoot and not undershoot,
                    "max_lift_peak_Ts_R": max_lift[i]["peak_Ts_R"], "max_lift_peak_nz_g": max_lift[i]["peak_nz_g"],
                    "down_min_nm": min(downs) if downs else math.nan, "down_max_nm": max(downs) if downs else math.nan,
                    "cross_max_nm": max(crosses) if crosses else math.nan, "target_down_nm": t_down,
                    "target_cross_nm": t_cross, "target_reachable": reachable})
    return out


def main(argv=None):
    import argparse
    from pathlib import Path

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=None, help="folder for corridor_states.png (none: the table only)")
    args = parser.parse_args(argv)
    ceiling = recovery_ceiling_ft()
    print("recovery ceiling (hdot = 0, alpha 52 deg, Ts <= %.0f R, nz <= %.1f g):" % (TS_LIMIT_R, NZ_LIMIT_G))
    for v, h in ceiling.items():
        print(f"  V {v:7.0f} ft/s: {h:8.0f} ft")
    rows = []
    for heading in (0.0, 10.0, -10.0):
        rows += entry_states(heading_deg=heading)
    print("gamma  V       heading  state       max-lift Ts / nz   footprint down (nm)   target down / cross  reachable")
    for r in rows:
        state = "overshoot" if r["overshoot"] else ("undershoot" if r["undershoot"] else "inside")
        print(f"{r['gamma_deg']:5.1f} {r['v_fps']:7.0f} {r['heading_deg']:6.1f}   {state:10s} {r['max_lift_peak_Ts_R']:6.0f} "
              f"{r['max_lift_peak_nz_g']:5.2f}      {r['down_min_nm']:7.0f} .. {r['down_max_nm']:7.0f}      "
              f"{r['target_down_nm']:7.0f} / {r['target_cross_nm']:6.0f}   {r['target_reachable']}")
    if args.out:
        from sim_core.studies.figures import pyplot, save_figure

        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        plt = pyplot()
        fig, ax = plt.subplots(figsize=(7, 5))
        for r in [r for r in rows if r["heading_deg"] == 0.0]:
            m = "^" if r["overshoot"] else ("v" if r["undershoot"] else "o")
            c = "C2" if r["target_reachable"] else "C3"
            ax.plot(r["v_fps"], r["gamma_deg"], m, color=c, ms=9)
        ax.set_xlabel("relative speed at 400,000 ft, ft/s")
        ax.set_ylabel("flight-path angle, deg")
        ax.set_title("entry states: o inside, ^ overshoot, v undershoot; green: target in the footprint")
        ax.grid(alpha=0.3)
        save_figure(fig, out / "corridor_states.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
