#!/usr/bin/env python3
"""Fly the TRFCS's held-out corridor states (issue 11: gamma -1.4..-2.0 deg x V 24,000..24,500 ft/s,
the fast corner, the nominal with C_L -12 % and other dispersed vehicles and air, the shallow
slow state, headings +-5..10 deg alone and with gamma / V off nominal) with a
control-law file, and print climb after the first pull-out, miss, peaks and alpha's minimum after
60 s (docs/trfcs_design.md's tables). Two workers. Run from the repository root:

    python tools/trfcs_heldout.py TRFCS_TOML [STATE,STATE,...] [OUT.json]

A STATE not in the set may be given as GAMMA_DEG/V_FPS[/HEADING_DEG], e.g. -1.35/24480.
"""
import json
import sys
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sim_core.scenario import resolve_scenario_path  # noqa: E402
from sim_core.studies.entry_claims import fly_metrics  # noqa: E402


def states():
    """label -> the scenario sections changed from `nominal`."""
    out = {}
    for g in (-1.4, -1.7, -2.0):
        for v in (24000.0, 24250.0, 24500.0):
            out[f"{g}/{v:.0f}"] = {"initial": {"flight_path_deg": g, "velocity_fps": v}}
    out["-1.6/24250"] = {"initial": {"flight_path_deg": -1.6, "velocity_fps": 24250.0}}
    out["-1.8/24500"] = {"initial": {"flight_path_deg": -1.8, "velocity_fps": 24500.0}}
    out["-1.5/24500"] = {"initial": {"flight_path_deg": -1.5, "velocity_fps": 24500.0}}
    out["nominal"] = {}
    out["nominal CL-12%"] = {"dispersion": {"cl_scale": 0.88}}
    # dispersed vehicles and air at the corridor Monte Carlo's edges (the down-range loop's table)
    for label, cl, cd, rho in (("L/D-16%", 0.90, 1.07, 1.05), ("L/D-14%", 0.91, 1.06, 0.97), ("CD+10% rho-15%", 1.0, 1.10, 0.85),
                               ("L/D+10%", 1.05, 0.955, 0.86), ("L/D+17%", 1.08, 0.92, 0.91), ("L/D+20%", 1.10, 0.92, 1.13)):
        out[f"nominal {label}"] = {"dispersion": {"cl_scale": cl, "cd_scale": cd, "density_scale": rho}}
    out["shallow slow -1.0/23500"] = {"initial": {"flight_path_deg": -1.0, "velocity_fps": 23500.0}}
    out["-1.0/24000"] = {"initial": {"flight_path_deg": -1.0, "velocity_fps": 24000.0}}
    out["-1.3/23700"] = {"initial": {"flight_path_deg": -1.3, "velocity_fps": 23700.0}}
    out["heading +5"] = {"initial": {"heading_deg": 5.0}}
    out["heading -5"] = {"initial": {"heading_deg": -5.0}}
    # the lateral guidance's held-out set (docs/trfcs_design.md, "The cross-range law"): headings
    # about the nominal, alone and with gamma / V inside the corridor
    for psi in (-10.0, -8.0, 8.0, 10.0):
        out[f"heading {psi:+.0f}"] = {"initial": {"heading_deg": psi}}
    for g, v, psi in ((-1.0, 24000.0, 10.0), (-1.45, 23750.0, -8.0), (-1.6, 24250.0, 10.0), (-1.2, 24250.0, -10.0)):
        out[f"{g}/{v:.0f} {psi:+.0f}"] = {"initial": {"flight_path_deg": g, "velocity_fps": v, "heading_deg": psi}}
    # fast, steep states between the grid's (no control law was tuned on them; issue 11, s6)
    for g, v in ((-1.9, 24400.0), (-1.6, 24400.0), (-1.75, 24350.0), (-1.5, 24300.0), (-1.3, 24450.0)):
        out[f"{g}/{v:.0f}"] = {"initial": {"flight_path_deg": g, "velocity_fps": v}}
    out["-1.8/24500 heading +8"] = {"initial": {"flight_path_deg": -1.8, "velocity_fps": 24500.0, "heading_deg": 8.0}}
    out["-1.7/24400 CL-10% rho+15%"] = {"initial": {"flight_path_deg": -1.7, "velocity_fps": 24400.0},
                                        "dispersion": {"cl_scale": 0.9, "density_scale": 1.15}}
    out["-1.9/24300 CD+10% rho-15%"] = {"initial": {"flight_path_deg": -1.9, "velocity_fps": 24300.0},
                                        "dispersion": {"cd_scale": 1.1, "density_scale": 0.85}}
    return out


def state_change(label):
    """The scenario sections a "GAMMA_DEG/V_FPS[/HEADING_DEG]" label changes from `nominal`."""
    values = [float(x) for x in label.split("/")]
    return {"initial": dict(zip(("flight_path_deg", "velocity_fps", "heading_deg"), values))}


def doc_for(trfcs, change):
    doc = tomllib.loads(resolve_scenario_path("nominal").read_text())
    doc["control"]["trfcs"] = trfcs
    for sec, kv in change.items():
        doc.setdefault(sec, {}).update(kv)
    return doc


if __name__ == "__main__":
    trfcs = str(Path(sys.argv[1]).resolve())
    only = sys.argv[2].split(",") if len(sys.argv) > 2 and sys.argv[2] else None
    st = states()
    for label in only or ():
        if label not in st:  # "GAMMA/V[/HEADING]": a state outside the held-out set
            st[label] = state_change(label)
    names = [n for n in st if not only or n in only]
    with ProcessPoolExecutor(2) as ex:
        res = list(ex.map(fly_metrics, [doc_for(trfcs, st[n]) for n in names]))
    print(f"{'state':26s} {'climb':>7s} {'miss':>7s} {'rtg':>7s} {'crtg':>6s} {'Ts':>6s} {'nz':>5s} {'qbar':>6s} {'amin':>5s} {'sw':>3s} end")
    for n, m in zip(names, res):
        print(f"{n:26s} {m['rise_ft']:7.0f} {m['miss_nm']:7.1f} {m['final_rtg_nm']:7.1f} {m['final_crtg_nm']:6.1f} {m['peak_Ts_R']:6.0f} {m['peak_nz_g']:5.2f} {m['peak_qbar_psf']:6.1f} {m['alpha_min_deg']:5.1f} {m['pitch_swings']:3d} {m['end_reason']} {m['wall_s']:.0f}s")
    if len(sys.argv) > 3:
        Path(sys.argv[3]).write_text(json.dumps(dict(zip(names, res)), indent=1))
