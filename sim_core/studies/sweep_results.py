"""A sweep's results table: its columns, the row of a flown run (from run_batch's whole track or
from a fan's end), and results.csv read and written.

Distances: ``downrange_nm`` / ``crossrange_nm`` are measured on the sphere of the run's
equatorial radius from the initial point, along and across the initial great circle (the
initial heading); crossrange is positive to the left of the initial track (north for an
eastward start). Latitudes are geocentric, longitudes Earth-relative.
"""

from __future__ import annotations

import csv
import math
import os
import tempfile
from pathlib import Path

from sim_core import variables as C
from sim_core.geometry import great_circle_point_rad, great_circle_ranges_nm
from sim_core.tables import read_csv
from sim_core.units import FT_PER_NM

# results.csv columns after run_id and the input columns (which depend on the spec)
OUTPUT_COLUMNS = (
    "end_reason", "end_time_s", "end_lat_deg", "end_lon_deg", "end_h_ft", "end_v_fps", "end_gamma_deg",
    "downrange_nm", "crossrange_nm",
    "peak_Ts_R", "peak_nz_g", "peak_qbar_psf", "peak_qdot_btu_ft2s",
    "final_rtg_nm", "final_crtg_nm", "final_dr_err_nm", "final_cr_err_nm",
)



def _output_row(final, peaks, end_reason, end_time_s, downrange_nm, crossrange_nm) -> dict:
    return {
        "end_reason": end_reason, "end_time_s": end_time_s,
        "end_lat_deg": final["lat_deg"], "end_lon_deg": final["lon_deg"], "end_h_ft": final["h_ft"],
        "end_v_fps": final["v_fps"], "end_gamma_deg": final["gamma_deg"],
        "downrange_nm": downrange_nm, "crossrange_nm": crossrange_nm,
        "peak_Ts_R": peaks["Ts_R"]["value"], "peak_nz_g": peaks["nz_g"]["value"],
        "peak_qbar_psf": peaks["qbar_psf"]["value"], "peak_qdot_btu_ft2s": peaks["qdot_btu_ft2s"]["value"],
        "final_rtg_nm": final["rtg_nm"], "final_crtg_nm": final["crtg_nm"],
        "final_dr_err_nm": final["dr_err_nm"], "final_cr_err_nm": final["cr_err_nm"],
    }


def result_row(scenario, result) -> dict:
    """The results row of a batch run (sim_core.batch.run_batch), from its whole track."""
    s, rows = result.summary, result.rows
    ic = scenario.initial
    down, cross = great_circle_ranges_nm(ic.latitude_deg, ic.longitude_deg, ic.heading_deg,
                                         rows[:, C.CH_LAT_DEG], rows[:, C.CH_LON_DEG], scenario.earth.re_ft)
    return _output_row(s["final"], s["peaks"], s["end_reason"], s["end_time_s"],
                       float(down[-1]), float(cross[-1]))


def fan_result_row(scenario, end) -> dict:
    """The results row of a run flown in a fan (sim_core.digital.fan), the same columns as
    result_row: the downrange of the end point is unwrapped against the fan's last sample."""
    from sim_core.dos.modes import END_REASON_NAMES

    row = end.row
    final = {name: float(row[C.CHANNEL_NAMES.index(name)]) for name in (
        "h_ft", "lat_deg", "lon_deg", "v_fps", "gamma_deg", "rtg_nm", "crtg_nm", "dr_err_nm", "cr_err_nm")}
    ic = scenario.initial
    down_rad, cross_rad = great_circle_point_rad(ic.latitude_deg, ic.longitude_deg, ic.heading_deg,
                                                 final["lat_deg"], final["lon_deg"])
    down_rad += 2.0 * math.pi * round((end.downrange_sample_rad - down_rad) / (2.0 * math.pi))
    nm_per_rad = scenario.earth.re_ft / FT_PER_NM
    down, cross = down_rad * nm_per_rad, cross_rad * nm_per_rad
    reason = END_REASON_NAMES.get(end.end_reason, str(end.end_reason))
    return _output_row(final, end.peaks, reason, float(row[C.CH_T_S]), down, cross)



def cell(value):
    if isinstance(value, str):
        return value
    return repr(float(value))


def row_cells(spec, run, out: dict):
    """The CSV cells of a run's row (a sweep_spec.Run and its output dict), floats by repr."""
    return [str(run.run_id)] + [cell(run.inputs[c]) for c in spec.input_columns] + [cell(out[c]) for c in OUTPUT_COLUMNS]


def read_results(path) -> list[dict]:
    """results.csv as a list of dicts (numbers as floats, run_id as int, end_reason as str).
    A torn last line (a kill mid-write) is set aside, to be flown again; a malformed row is an
    error naming the file and line (sim_core.tables), never dropped."""
    path = Path(path)
    if path.stat().st_size == 0:
        return []
    return read_csv(path, text_columns=("end_reason",), int_columns=("run_id",), allow_torn_last_line=True).rows()


def read_header(path):
    """results.csv's column names, or None when its header line is torn."""
    with open(path, newline="") as f:
        first = f.readline()
    return tuple(next(csv.reader([first]))) if first.endswith("\n") else None


def write_sorted(spec, path, rows):
    """Write the rows (one per run id, the last given wins) sorted by run id, atomically; returns them."""
    rows = sorted({r["run_id"]: r for r in rows}.values(), key=lambda r: r["run_id"])
    fd, tmp = tempfile.mkstemp(prefix=".results-", suffix=".csv", dir=path.parent)
    with os.fdopen(fd, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(spec.columns)
        for r in rows:
            w.writerow([str(r["run_id"])] + [r[c] if isinstance(r[c], str) else repr(float(r[c]))
                                               for c in spec.columns[1:]])
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return rows

