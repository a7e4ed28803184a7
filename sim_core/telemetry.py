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
        "wall_time_s": wall_s,
        "times_real_time": t_end / wall_s if wall_s > 0 else float("inf"),
    }


def read_telemetry(path):
    """A run's telemetry (telemetry.csv or .parquet) as {channel: array}; ``mode`` as zeros (the
    plots do not use it)."""
    from sim_core.tables import read_table

    table = read_table(path, text_columns=("mode",))
    return {name: (np.zeros(len(table)) if name == "mode" else table.columns[name]) for name in table.header}
