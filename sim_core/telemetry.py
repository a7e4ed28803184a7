"""Telemetry rows as the run folder keeps them, below every runner: the peaks of a run, the mode
column's names, telemetry.csv, summary.json's contents. The batch runner, the executive, the recorder and the replay all
use these; none of them is needed to use these."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sim_core import variables as C
from sim_core.dos.modes import END_REASON_NAMES, EndReason, Mode


def _peak(rows, channel, absolute=False):
    values = np.abs(rows[:, channel]) if absolute else rows[:, channel]
    finite = np.where(np.isfinite(values), values, -np.inf)
    i = int(np.argmax(finite))
    return {"value": float(rows[i, channel]), "t_s": float(rows[i, C.CH_T_S])}


def peaks_of(rows: np.ndarray) -> dict:
    return {name: _peak(rows, C.CHANNEL_NAMES.index(name)) for name in ("Ts_R", "T_R", "nz_g", "qbar_psf", "qdot_btu_ft2s")}


def mode_name(code: float) -> str:
    try:
        return Mode(int(code)).name
    except ValueError:
        return str(code)


def write_telemetry_csv(rows: np.ndarray, path: Path):
    """Channel names (units in the names) as the header; the mode column as its name."""
    with open(path, "w", newline="") as f:
        f.write(",".join(C.CHANNEL_NAMES) + "\n")
        for row in rows:
            cells = [repr(float(v)) for v in row]
            cells[C.CH_MODE] = mode_name(row[C.CH_MODE])
            f.write(",".join(cells) + "\n")


# the issue-11 claim's bounds on "the target reached" at the end of entry
TARGET_RANGE_NM = 10.0
TARGET_CROSS_NM = 2.0


def target_outcome(scenario, last, end_reason: str) -> dict:
    """Whether the entry ended at its target (range to go and cross range inside the bounds) and,
    if not, why, in words: what ended the run, and how far short, past or off track it was (the
    range to go is a distance; the target lies behind when the heading error exceeds 90 deg)."""
    rtg, crtg = float(last[C.CH_RTG_NM]), float(last[C.CH_CRTG_NM])
    behind = abs(float(last[C.CH_HEADING_ERR_DEG])) > 90.0
    reached = abs(rtg) <= TARGET_RANGE_NM and abs(crtg) <= TARGET_CROSS_NM
    mode = str(scenario.control.get("mode", "auto")) if model_has_control(scenario) else "none"
    if reached:
        reason = f"reached: {rtg:.1f} nm to go, {crtg:.1f} nm cross range"
    else:
        where = []
        if abs(rtg) > TARGET_RANGE_NM:
            where.append(f"{abs(rtg):.0f} nm past the target" if behind else f"{abs(rtg):.0f} nm short")
        if abs(crtg) > TARGET_CROSS_NM:
            where.append(f"{abs(crtg):.0f} nm off track")
        if end_reason != "end_of_entry_velocity":
            why = f"the run ended on {end_reason} before the end-of-entry speed"
        elif mode != "auto":
            why = f"no guidance flew it (control mode {mode})"
        elif abs(rtg) > TARGET_RANGE_NM and behind:
            why = "the entry had more energy than the target's range could take"
        elif abs(rtg) > TARGET_RANGE_NM:
            why = (f"the end-of-entry speed ({float(last[C.CH_V_FPS]):.0f} ft/s) came with the down-range error at "
                   f"{float(last[C.CH_DR_ERR_NM]):.0f} nm: the entry's energy did not reach the target")
        else:
            why = "the guidance did not null its errors by the end-of-entry speed"
        reason = f"not reached: {', '.join(where)}; {why}"
    return {"reached": bool(reached), "rtg_nm": rtg, "crtg_nm": crtg, "reason": reason}


def model_has_control(scenario) -> bool:
    return getattr(scenario, "model", "hybrid") == "hybrid"


def summarize(scenario, rows: np.ndarray, reason: EndReason, wall_s: float, model: str) -> dict:
    last = rows[-1]
    t_end = float(last[C.CH_T_S])
    earth = scenario.earth.as_dict()
    return {
        "scenario": scenario.name,
        "model": model,
        "end_reason": END_REASON_NAMES.get(reason, reason.name.lower()),
        "end_time_s": t_end,
        "frames": int(rows.shape[0] - 1),
        "dlt_s": scenario.dlt_s,
        "earth": {k: earth[k] for k in ("model", "gm_ft3_s2", "j", "j2", "re_ft", "e2", "omega_rad_s")},
        "peaks": peaks_of(rows),
        "final": {name: float(last[C.CHANNEL_NAMES.index(name)]) for name in (
            "h_ft", "lat_deg", "lon_deg", "v_fps", "gamma_deg", "sigma_deg", "rtg_nm", "crtg_nm",
            "dr_err_nm", "cr_err_nm", "qts_btu_ft2")},
        "target": target_outcome(scenario, last, END_REASON_NAMES.get(reason, reason.name.lower())),
        "wall_time_s": wall_s,
        "times_real_time": t_end / wall_s if wall_s > 0 else float("inf"),
    }


def read_telemetry(path):
    """A run's telemetry (telemetry.csv or .parquet) as {channel: array}; ``mode`` as zeros (the
    plots do not use it)."""
    from sim_core.tables import read_table

    table = read_table(path, text_columns=("mode",))
    return {name: (np.zeros(len(table)) if name == "mode" else table.columns[name]) for name in table.header}
