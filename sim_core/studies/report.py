"""Reports: PNG figures (matplotlib, Agg) and a short report.md, for a batch folder, a sweep
folder, or one of the one-command studies (``report_study(name, out)``):

- ``howe_rk4_precision``: seed 000 Figure 1, RK4 in float32 vs float64 on an orbit whose apogee
  is the Earth-Moon distance (position error against Kepler);
- ``howe_energy_constraint``: seed 000 Figures 6-7, a highly eccentric orbit whose solution
  decays (an integrator leak) until the energy-constraint term is switched on;
- ``computing_delay``: seed 000 Figure 4's law, measured (sim_core/studies/computing_delay.py);
- ``footprint``: seed 000 Figures 8-9, altitude vs downrange for a set of banks and the impact
  footprint of a bank sweep;
- ``betts``: Betts' Shuttle benchmark, the fixed-bank footprint beside his optimum;
- ``trfcs``: seed 001 Figures 3, 5 and 6 from the hybrid ``nominal_fixed`` and ``nominal`` runs
  and a 3dof alpha x bank energy-management footprint.

This module draws and writes; the numbers come from the studies it plots
(sim_core/studies/howe_orbits.py, corridor.py, computing_delay.py, betts.py, the sweeps).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from sim_core import variables as C
from sim_core.digital.earth import WGS84_RE_FT
from sim_core.studies.corridor_boundaries import TS_LIMIT_R, corridor_lines
from sim_core.studies.figures import pyplot as _plt, save_figure as _save
from sim_core.studies.howe_orbits import R_APOGEE_FT, apogees, energy_constraint, rk4_precision
from sim_core.telemetry import read_telemetry  # noqa: F401 (public here too: the studies read it from here)



def _write_md(out_dir, title, sections):
    """sections: list of (heading, text, png or None)."""
    lines = [f"# {title}", ""]
    for heading, text, png in sections:
        lines += [f"## {heading}", ""]
        if text:
            lines += [text, ""]
        if png is not None:
            lines += [f"![{heading}]({Path(png).name})", ""]
    path = Path(out_dir) / "report.md"
    path.write_text("\n".join(lines))
    return path


# ------------------------------------------------------------------------------------------------
# A batch folder
# ------------------------------------------------------------------------------------------------

def _target_from(tel, radius_ft):
    """The target from the first row's range to go and bearing (spherical forward problem)."""
    from sim_core.geometry import point_at

    return point_at(tel["lat_deg"][0], tel["lon_deg"][0], tel["rtg_nm"][0], 90.0 - tel["sigma_t_deg"][0], radius_ft)


def _vehicle_of(summary):
    """The run's vehicle (mass, S, R_n) and atmosphere model if its scenario can be found."""
    try:
        from sim_core.prepare import vehicle_for
        from sim_core.scenario import load_scenario

        sc = load_scenario(summary.get("scenario", ""))
        v = vehicle_for(sc)
        return v.mass_slug, v.s_ft2, v.nose_radius_ft, sc.atmosphere, v.name
    except Exception:
        from sim_core.vehicle import load_vehicle

        v = load_vehicle("trfcs_glider")
        return v.mass_slug, v.s_ft2, v.nose_radius_ft, "us1962", v.name + " (default: scenario not found)"


def plot_corridor(ax, runs, summary):
    mass, s, rn, atm, vname = _vehicle_of(summary)
    v = np.linspace(3000.0, 26000.0, 300)
    styles = [("--", "grey"), ("-.", "grey"), (":", "k"), ("--", "tab:red")]
    for (label, h), (ls, col) in zip(corridor_lines(v, mass, s, rn, atmosphere=atm).items(), styles):
        ax.plot(v / 1000, h / 1000, ls=ls, color=col, lw=1.2, label=label)
    for label, tel in runs:
        ax.plot(tel["v_fps"] / 1000, tel["h_ft"] / 1000, lw=1.5, label=label)
    ax.set_xlabel("velocity, 1000 ft/s")
    ax.set_ylabel("altitude, 1000 ft")
    ax.set_ylim(0, 420)
    ax.set_xlim(0, 27)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title(f"altitude vs velocity and entry corridor (W/S of {vname}: {mass * 32.174 / s:.0f} psf)", fontsize=9)
    return mass * 32.174 / s


def report_run(run_dir, out_dir=None):
    run_dir = Path(run_dir)
    out = Path(out_dir) if out_dir else run_dir
    out.mkdir(parents=True, exist_ok=True)
    plt = _plt()
    tel = read_telemetry(run_dir / "telemetry.csv")
    summary = json.loads((run_dir / "summary.json").read_text()) if (run_dir / "summary.json").exists() else {}
    name = summary.get("scenario", run_dir.name)

    fig, ax = plt.subplots(figsize=(7, 5))
    ws = plot_corridor(ax, [(name, tel)], summary)
    p1 = _save(fig, out / "corridor.png")

    has_attitude = "alpha_deg" in tel and "bank_deg" in tel
    fig, axs = plt.subplots(3 if has_attitude else 2, 2, figsize=(10, 10 if has_attitude else 7), sharex=True)
    t = tel["t_s"]
    axs[0, 0].plot(t, tel["h_ft"] / 1000)
    axs[0, 0].set_ylabel("altitude, 1000 ft")
    axs[0, 1].plot(t, tel["v_fps"] / 1000)
    axs[0, 1].set_ylabel("velocity, 1000 ft/s")
    axs[1, 0].plot(t, tel["Ts_R"], label="Ts (stagnation)")
    axs[1, 0].plot(t, tel["T_R"], label="T (nose sensor)")
    axs[1, 0].axhline(TS_LIMIT_R, color="r", ls=":", lw=1, label=f"Ts limit {TS_LIMIT_R:.0f} R")
    axs[1, 0].set_ylabel("temperature, deg R")
    axs[1, 0].legend(fontsize=7)
    axs[1, 1].plot(t, tel["nz_g"], label="nz")
    axs[1, 1].plot(t, tel["qbar_psf"] / 100, label="qbar / 100 psf")
    axs[1, 1].set_ylabel("load factor, g")
    axs[1, 1].legend(fontsize=7)
    if has_attitude:  # the control law's outputs beside the trajectory they shape
        axs[2, 0].plot(t, tel["alpha_deg"])
        axs[2, 0].set_ylabel("angle of attack, deg")
        axs[2, 1].plot(t, tel["bank_deg"])
        axs[2, 1].set_ylabel("bank angle, deg")
    for a in axs.flat:
        a.grid(alpha=0.3)
    for a in axs[-1]:
        a.set_xlabel("time, s")
    fig.suptitle(name)
    p2 = _save(fig, out / "time_histories.png")

    fig, ax = plt.subplots(figsize=(7, 4.5))
    tel = dict(tel, lon_deg=np.degrees(np.unwrap(np.radians(tel["lon_deg"]))))
    ax.plot(tel["lon_deg"], tel["lat_deg"], label="ground track")
    ax.plot(tel["lon_deg"][0], tel["lat_deg"][0], "go", label="start")
    ax.plot(tel["lon_deg"][-1], tel["lat_deg"][-1], "ks", label="end")
    try:
        tlat, tlon = _target_from(tel, summary.get("earth", {}).get("re_ft", WGS84_RE_FT))
        ax.plot(tlon, tlat, "r*", ms=12, label="target")
    except (KeyError, ValueError):
        pass
    lo, hi = ax.get_ylim()
    if hi - lo < 10.0:  # an equatorial track: keep a readable latitude span
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - 5.0, mid + 5.0)
    ax.set_xlabel("longitude, deg")
    ax.set_ylabel("latitude (geocentric), deg")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{name}: ground track")
    p3 = _save(fig, out / "ground_track.png")

    text = ""
    if summary:
        pk = summary["peaks"]
        text = (f"{summary['end_reason']} at t = {summary['end_time_s']:.0f} s; peaks: Ts {pk['Ts_R']['value']:.0f} R, "
                f"nz {pk['nz_g']['value']:.2f} g, qbar {pk['qbar_psf']['value']:.0f} psf, "
                f"qdot {pk['qdot_btu_ft2s']['value']:.1f} BTU/(ft^2 s); final range errors "
                f"DR {summary['final']['dr_err_nm']:.1f} nmi, CR {summary['final']['cr_err_nm']:.1f} nmi.")
    sections = [
        ("Summary", text, None),
        ("Altitude vs velocity", f"Corridor lines for W/S = {ws:.0f} psf: equilibrium glide at C_L 0.4 and 0.8, "
         f"qbar 400 psf, Ts {TS_LIMIT_R:.0f} R (Sutton-Graves at the vehicle's nose radius).", p1),
        ("Time histories", "", p2),
        ("Ground track", "The target is recovered from the first frame's range to go and bearing.", p3),
    ]
    branches = report_branches(run_dir, out)  # the flight's branches beside it (sim_core.branching), if any
    if branches is not None:
        sections.append(("Branches", *branches))
    md = _write_md(out, f"Run {name}", sections)
    return md


def report_branches(run_dir, out_dir, channels=("h_ft", "v_fps", "Ts_R", "nz_g", "qbar_psf", "bank_deg")):
    """The branches' section of a run's report (sim_core/studies/debrief.py compares them): (markdown text, overlaid time histories PNG), or
    None when the run has no branches."""
    from sim_core.studies.debrief import SCORE_FORMULA, branch_family, branch_metrics, branch_table_md

    family = branch_family(run_dir)
    if len(family) < 2:
        return None
    rows = [branch_metrics(d) for d in family]
    plt = _plt()
    fig, axs = plt.subplots(len(channels), 1, figsize=(9, 2.2 * len(channels)), sharex=True)
    for d, r in zip(family, rows):
        if "problem" in r:
            continue
        tel = read_telemetry(d / "telemetry.csv")
        for ax, name in zip(axs, channels):
            ax.plot(tel["t_s"], tel[name], lw=1.2, label=d.name)
            if r["fork_t_s"] is not None:
                ax.axvline(r["fork_t_s"], color="0.6", lw=0.6, ls=":")
    for ax, name in zip(axs, channels):
        v = C.BY_NAME[name]
        for L in (v.limit_min, v.limit_max):
            if L is not None:
                ax.axhline(L, color="r", ls="--", lw=0.8)
        ax.set_ylabel(name, fontsize=8)
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=7)
    axs[-1].set_xlabel("time, s")
    fig.suptitle(f"branches of {family[0].name}")
    png = _save(fig, Path(out_dir) / "branches.png")
    text = (f"{len(family)} branches (dotted lines: the forks). {SCORE_FORMULA}.\n\n" + branch_table_md(rows))
    return text, png


# ------------------------------------------------------------------------------------------------
# A sweep folder
# ------------------------------------------------------------------------------------------------

def _wrap_lon(lon, ref):
    """Longitudes within 180 deg of ref (no jump across the date line)."""
    return ((np.asarray(lon, dtype=float) - ref + 180.0) % 360.0) - 180.0 + ref


def _wrapped_rows(rows):
    ref = float(np.median([r["end_lon_deg"] for r in rows]))
    return [dict(r, end_lon_deg=float(_wrap_lon(r["end_lon_deg"], ref))) for r in rows]


def plot_footprint(ax, rows, color_key=None, line_key=None):
    ref = float(np.median([r["end_lon_deg"] for r in rows]))
    rows = [dict(r, end_lon_deg=float(_wrap_lon(r["end_lon_deg"], ref))) for r in rows]
    lon = np.array([r["end_lon_deg"] for r in rows])
    lat = np.array([r["end_lat_deg"] for r in rows])
    if line_key and line_key in rows[0]:
        for value in sorted({r[line_key] for r in rows}):
            sel = [r for r in rows if r[line_key] == value]
            other = [k for k in ("bank_deg", "alpha_deg") if k != line_key]
            if other and other[0] in sel[0]:
                sel.sort(key=lambda r: r[other[0]])
            ax.plot([r["end_lon_deg"] for r in sel], [r["end_lat_deg"] for r in sel], "-", lw=0.8,
                    label=f"{line_key} = {value:g}")
    c = np.array([r[color_key] for r in rows]) if color_key else None
    sc = ax.scatter(lon, lat, c=c, s=14, cmap="coolwarm", zorder=3)
    if color_key:
        _plt().colorbar(sc, ax=ax, label=color_key)
    ax.set_xlabel("end longitude, deg")
    ax.set_ylabel("end latitude, deg")
    ax.grid(alpha=0.3)
    return sc


def report_sweep(sweep_dir, out_dir=None):
    from sim_core.studies.sweep import read_results

    sweep_dir = Path(sweep_dir)
    out = Path(out_dir) if out_dir else sweep_dir
    out.mkdir(parents=True, exist_ok=True)
    plt = _plt()
    rows = read_results(sweep_dir / "results.csv")
    if not rows:
        raise ValueError(f"report: {sweep_dir / 'results.csv'} has no rows")
    meta = json.loads((sweep_dir / "sweep.json").read_text()) if (sweep_dir / "sweep.json").exists() else {}
    inputs = meta.get("input_columns") or [k for k in rows[0] if k not in ("run_id",) and not k.startswith(("end_", "peak", "final", "down", "cross"))]
    title = meta.get("title", sweep_dir.name)
    color = "bank_deg" if "bank_deg" in inputs else inputs[0]
    line = "alpha_deg" if ("alpha_deg" in inputs and len({r["alpha_deg"] for r in rows}) > 1) else None

    fig, ax = plt.subplots(figsize=(7.5, 5))
    plot_footprint(ax, rows, color_key=color, line_key=line)
    if line:
        ax.legend(fontsize=7)
    ax.set_title(f"{title}: landing footprint ({len(rows)} runs)")
    p1 = _save(fig, out / "footprint.png")

    fig, ax = plt.subplots(figsize=(7.5, 5))
    sc = ax.scatter([r["downrange_nm"] for r in rows], [r["crossrange_nm"] for r in rows],
                    c=[r["peak_Ts_R"] for r in rows], s=14, cmap="inferno")
    plt.colorbar(sc, ax=ax, label="peak Ts, deg R")
    ax.set_xlabel("downrange from the start, nmi")
    ax.set_ylabel("crossrange (left +), nmi")
    ax.grid(alpha=0.3)
    ax.set_title(f"{title}: downrange / crossrange, colour = peak stagnation temperature")
    p2 = _save(fig, out / "range_crossrange.png")

    reasons = {}
    for r in rows:
        reasons[r["end_reason"]] = reasons.get(r["end_reason"], 0) + 1
    text = (f"{len(rows)} runs, kind {meta.get('kind', '?')}, model {meta.get('model', '?')}; inputs "
            f"{', '.join(inputs)}. End reasons: {', '.join(f'{k} {v}' for k, v in sorted(reasons.items()))}. "
            f"Downrange {min(r['downrange_nm'] for r in rows):.0f}-{max(r['downrange_nm'] for r in rows):.0f} nmi, "
            f"crossrange {min(r['crossrange_nm'] for r in rows):.0f}-{max(r['crossrange_nm'] for r in rows):.0f} nmi.")
    sections = [("Summary", text, None), ("Footprint", "", p1), ("Downrange and crossrange", "", p2),
                ("Statistics of the results", statistics_table(rows), None)]
    if meta.get("kind") == "monte_carlo":
        sections.append(("Dispersions", "Each output's histogram over the runs, its mean (solid) and "
                         "mean +/- 3 sigma (dashed).", _dispersion_figure(plt, rows, title, out)))
    return _write_md(out, f"Sweep {title}", sections)


# the results columns a sweep's statistics cover, in the table's order
STATISTICS_COLUMNS = ("end_time_s", "end_h_ft", "end_v_fps", "end_gamma_deg", "downrange_nm", "crossrange_nm",
                      "peak_Ts_R", "peak_nz_g", "peak_qbar_psf", "peak_qdot_btu_ft2s", "final_rtg_nm",
                      "final_crtg_nm", "final_dr_err_nm", "final_cr_err_nm")


def result_statistics(rows, columns=STATISTICS_COLUMNS):
    """{column: {n, mean, std, min, p05, p50, p95, max}} over the rows' finite values (std with
    n - 1; percentiles linear between order statistics, numpy's default)."""
    stats = {}
    for col in columns:
        values = np.array([r[col] for r in rows if col in r], dtype=float)
        values = values[np.isfinite(values)]
        if values.size == 0:
            continue
        p05, p50, p95 = np.percentile(values, [5.0, 50.0, 95.0])
        stats[col] = {"n": int(values.size), "mean": float(values.mean()),
                      "std": float(values.std(ddof=1)) if values.size > 1 else 0.0,
                      "min": float(values.min()), "p05": float(p05), "p50": float(p50), "p95": float(p95),
                      "max": float(values.max())}
    return stats


def statistics_table(rows):
    """result_statistics as a Markdown table (4 significant digits)."""
    keys = ("n", "mean", "std", "min", "p05", "p50", "p95", "max")
    lines = ["| column | " + " | ".join(keys) + " |", "| --- |" + " ---: |" * len(keys)]
    for col, st in result_statistics(rows).items():
        lines.append(f"| `{col}` | " + " | ".join(f"{st[k]:.4g}" for k in keys) + " |")
    return "\n".join(lines)


def _dispersion_figure(plt, rows, title, out):
    cols = ("final_rtg_nm", "final_crtg_nm", "peak_Ts_R", "peak_nz_g", "peak_qbar_psf", "end_time_s")
    stats = result_statistics(rows, cols)
    fig, axes = plt.subplots(2, 3, figsize=(11, 6))
    for ax, col in zip(axes.flat, cols):
        if col not in stats:
            ax.set_visible(False)
            continue
        st = stats[col]
        ax.hist([r[col] for r in rows if np.isfinite(r[col])], bins=min(40, max(5, st["n"] // 10)), color="0.6")
        ax.axvline(st["mean"], color="C0")
        for k in (-3.0, 3.0):
            ax.axvline(st["mean"] + k * st["std"], color="C0", ls="--", lw=0.8)
        ax.set_xlabel(col)
        ax.set_title(f"mean {st['mean']:.4g}, sigma {st['std']:.3g}", fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(f"{title}: dispersions over {len(rows)} runs")
    return _save(fig, out / "dispersion.png")


# ------------------------------------------------------------------------------------------------
# An optimization study's report (sim_core/studies/optimize.py): convergence, and the best candidate's cases against the current design's
# ------------------------------------------------------------------------------------------------

OPTIMIZATION_REPORT_METRICS = ("rise_ft", "alpha_min_deg", "alpha_max_deg", "pitch_swings", "peak_Ts_R", "peak_nz_g",
                  "peak_qbar_psf", "miss_nm")


def report_study_dir(study_dir, out_dir=None):
    """DIR/report.md with convergence.png and cases.png (best trial against the baseline design)."""
    from sim_core.studies.optimize import STATS, read_rows

    study_dir = Path(study_dir)
    out = Path(out_dir) if out_dir else study_dir
    out.mkdir(parents=True, exist_ok=True)
    trials = read_rows(study_dir / "trials.csv")
    cases = read_rows(study_dir / "cases.csv")
    if not trials:
        raise ValueError(f"report: {str(study_dir)!r} holds no finished trial")
    plt = _plt()
    n = np.array([int(r["trial"]) for r in trials])
    value = np.array([float(r["value"]) for r in trials])
    objective = np.array([float(r["objective"]) for r in trials])
    feasible = np.array([int(r["feasible"]) for r in trials], dtype=bool)
    best = min(trials, key=lambda r: (float(r["value"]), int(r["trial"])))
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    ax.semilogy(n[~feasible], value[~feasible], "x", color="0.6", label="infeasible (penalized value)")
    ax.semilogy(n[feasible], objective[feasible], "o", color="C0", label="feasible (objective)")
    ax.semilogy(n, np.minimum.accumulate(value), "-", color="C3", label="best so far")
    ax.set_xlabel("trial")
    ax.set_ylabel("value (objective + penalty x violation)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    p1 = _save(fig, out / "convergence.png")

    by = {}
    for r in cases:
        by.setdefault(r["trial"], []).append(r)
    base, top = by.get("baseline", []), by.get(str(best["trial"]), [])
    fig, axs = plt.subplots(2, 4, figsize=(13, 6))
    for a, m in zip(axs.flat, OPTIMIZATION_REPORT_METRICS):
        for rows, label, mk in ((base, "current design", "s"), (top, f"best (trial {best['trial']})", "o")):
            a.plot([int(r["case"]) for r in rows], [float(r[m]) for r in rows], mk, label=label, alpha=0.8)
        a.set_title(m, fontsize=9)
        a.set_xlabel("case")
        a.grid(alpha=0.3)
    axs.flat[0].legend(fontsize=7)
    p2 = _save(fig, out / "cases.png")

    def table(rows):
        head = "| case | end | " + " | ".join(OPTIMIZATION_REPORT_METRICS) + " |"
        lines = [head, "|" + "---|" * (len(OPTIMIZATION_REPORT_METRICS) + 2)]
        for r in rows:
            lines.append(f"| {r['case']} | {r['end_reason']} | " + " | ".join(f"{float(r[m]):.4g}" for m in OPTIMIZATION_REPORT_METRICS) + " |")
        return "\n".join(lines)

    params = [k for k in trials[0] if k not in ("trial", "objective", "value", "feasible", "wall_s") and "." in k
              and k.split(".", 1)[0] not in STATS]
    text = (f"{len(trials)} trials; best trial {best['trial']}: objective {float(best['objective']):.4g}, "
            f"{'feasible' if int(best['feasible']) else 'infeasible'}; mean wall time per trial "
            f"{np.mean([float(r['wall_s']) for r in trials]):.1f} s.\n\n"
            + "\n".join(f"- `{k}` = {float(best[k]):.5g}" for k in params))
    baseline = (study_dir / "baseline.txt").read_text() if (study_dir / "baseline.txt").is_file() else ""
    return _write_md(out, f"Optimization study {study_dir.name}", [
        ("Best candidate", text, None),
        ("Convergence", "", p1),
        ("The current design (baseline)", f"```\n{baseline}```\n\n" + table(base), None),
        ("The best candidate's cases against the current design's", table(top), p2),
    ])


def report_dir(path, out_dir=None):
    path = Path(path)
    if (path / "results.csv").is_file():
        return report_sweep(path, out_dir)
    if (path / "telemetry.csv").is_file():
        return report_run(path, out_dir)
    if (path / "trials.csv").is_file():
        return report_study_dir(path, out_dir)
    raise ValueError(f"report: {str(path)!r} holds neither telemetry.csv (a batch run), results.csv (a sweep) "
                     f"nor trials.csv (an optimization study)")


# ------------------------------------------------------------------------------------------------
# Studies
# ------------------------------------------------------------------------------------------------

# --- seed 000 Figure 1: RK4 word length on an Earth-Moon orbit ---------------------------------

def study_rk4_precision(out, dt_s=10.0):
    t, exact, res, half_period, n = rk4_precision(dt_s)
    r = np.hypot(*exact.T)
    plt = _plt()
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.5))
    for name, err in res.items():
        err = np.maximum(err, 1e-3)  # log axes; the start is exact
        axs[0].plot(t / 86400, err, label=f"{name} ({'24' if name == 'float32' else '53'}-bit mantissa)")
        axs[1].plot(r / R_APOGEE_FT * 60, err, label=name)
    axs[0].axhline(30000, color="grey", ls=":", lw=1)
    axs[0].axhline(2000, color="grey", ls="--", lw=1)
    axs[0].text(0.1, 31000, "Howe single: 30,000 ft", fontsize=7)
    axs[0].text(0.1, 2300, "Howe double: < 2,000 ft", fontsize=7)
    axs[0].set_xlabel("time from perigee, days")
    axs[0].set_ylabel("position error vs Kepler, ft")
    axs[0].set_yscale("log")
    axs[1].set_xlabel("check point (60 = lunar distance; proportional to distance)")
    axs[1].set_yscale("log")
    for ax in axs:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"RK4, step {dt_s:g} s, perigee 300 km to apogee 384,400 km (seed 000 Figure 1)")
    p = _save(fig, out / "howe_rk4_precision.png")
    text = (f"Position error at apogee ({half_period / 86400:.2f} days, {n} steps of {dt_s:g} s): float32 "
            f"{res['float32'][-1]:,.0f} ft (max {res['float32'].max():,.0f}), float64 {res['float64'][-1]:,.2f} ft "
            f"(max {res['float64'].max():,.2f}). Howe (Link study): ~30,000 ft single (24-bit), < 2,000 ft double. "
            "The reference is the exact Kepler solution; the double-precision error is RK4 truncation, "
            "almost all of it picked up at perigee.")
    return [("RK4 single vs double precision (seed 000 Figure 1)", text, p)], res


# --- seed 000 Figures 6-7: energy constraint -----------------------------------------------------

def study_energy_constraint(out, rho_p=0.121, rho_a=1.881, leak=2.0e-4, gain=2.0, orbits_off=75, orbits_on=10):
    """Howe's Figures 6-7 (sim_core.studies.howe_orbits.energy_constraint): the orbit with the
    constraint from the start, and decaying without it until it is switched on."""
    s1, s2, s6, t_on, period = energy_constraint(rho_p, rho_a, leak, gain, orbits_off, orbits_on)
    plt = _plt()
    fig, axs = plt.subplots(2, 1, figsize=(10, 6.5))
    axs[0].plot(s6.t, s6.y[0])
    axs[0].axhline(rho_a, color="grey", ls=":", lw=1)
    axs[0].set_title(f"Figure 6: perigee {rho_p}, apogee {rho_a} (ideal), energy constraint on (k = {gain:g})", fontsize=9)
    axs[0].set_xlabel("dimensionless time")
    axs[0].set_ylabel("rho = r / r0")
    axs[1].plot(s1.t, s1.y[0], lw=0.5, label="energy constraint off (integrator leak decays the orbit)")
    axs[1].plot(s2.t, s2.y[0], lw=0.5, color="C3", label="energy constraint on")
    axs[1].axvline(t_on, color="k", ls="--", lw=0.8)
    axs[1].axhline(rho_a, color="grey", ls=":", lw=1)
    axs[1].set_xlabel("dimensionless time")
    axs[1].set_ylabel("rho")
    axs[1].legend(fontsize=7, loc="lower left")
    axs[1].set_title(f"Figure 7: {orbits_off} orbits without the constraint, then with it", fontsize=9)
    for ax in axs:
        ax.grid(alpha=0.3)
    p = _save(fig, out / "howe_energy_constraint.png")

    t_a1, a1 = apogees(s1)
    t_a2, a2 = apogees(s2)
    t_a6, a6 = apogees(s6)
    text = (f"Ideal apogee {rho_a}; with the constraint on from the start the apogee is {a6[-1]:.4f} (Howe's analog: "
            f"1.877). Leak {leak:g}: after {orbits_off} orbits without the constraint the apogee has decayed to "
            f"{a1[-1]:.3f}; the first apogee after switching it on is {a2[0]:.4f} (t + {(t_a2[0] - t_on) / period:.2f} "
            f"orbits), then {a2[1]:.4f}: it comes back within one cycle, as Howe reports.")
    return [("Energy constraint (seed 000 Figures 6-7)", text, p)], {"apogee_off": a1[-1], "apogee_on": list(a2[:3])}


# --- computing delay -----------------------------------------------------------------------------

def study_computing_delay(out):
    from sim_core.studies.computing_delay import (
        HOWE_OMEGA_RAD_S,
        compensated_delta_zeta,
        delay_law,
        first_order_delta_zeta,
        loglog_slope,
    )

    frames = np.array([0.5e-3, 1e-3, 2e-3, 4e-3, 8e-3, 16e-3])
    unc = delay_law(frames, compensate=False)
    com = delay_law(frames, compensate=True)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.loglog(frames * 1e3, [abs(p.delta_zeta) for p in unc], "o", label="uncompensated, measured")
    ax.loglog(frames * 1e3, [abs(first_order_delta_zeta(T)) for T in frames], "-", color="C0", lw=0.8,
              label="0.75 omega T (first order)")
    ax.loglog(frames * 1e3, [abs(p.delta_zeta) for p in com], "s", color="C3", label="compensated (alpha + 1.5 alpha' T), measured")
    ax.loglog(frames * 1e3, [abs(compensated_delta_zeta(T)) for T in frames], "-", color="C3", lw=0.8,
              label="(omega T)^3 / 2 (z-domain)")
    ax.axhline(0.01, color="grey", ls=":", lw=1)
    ax.text(frames[0] * 1e3, 0.012, "1 % damping-ratio error", fontsize=7)
    ax.set_xlabel("frame time T (= computing delay), ms")
    ax.set_ylabel("|damping-ratio error|")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    ax.set_title(f"Howe's computing-delay law, omega = {HOWE_OMEGA_RAD_S:g} rad/s (seed 000 Figure 4 loop)", fontsize=9)
    p = _save(fig, out / "computing_delay.png")
    s_u = loglog_slope(frames, [p.delta_zeta for p in unc])
    s_c = loglog_slope(frames, [p.delta_zeta for p in com])
    i1 = list(frames).index(1e-3)
    text = (f"At T = 1 ms the uncompensated damping error is {unc[i1].delta_zeta:+.4f} (Howe: T <= 1 ms keeps it under "
            f"1 %); log-log slopes: uncompensated {s_u:.2f} (first order), compensated {s_c:.2f} (third order; "
            "Howe's text says fourth, see computing_delay.py).")
    return [("Computing delay (seed 000 Figure 4 law)", text, p)], {"slope_uncompensated": s_u, "slope_compensated": s_c}


# --- footprints (seed 000 Figures 8-9, Betts, seed 001 Figure 6) --------------------------------

def _fresh(path):
    """A study recomputes: an old sweep folder (which run_sweep would resume) is removed."""
    import shutil

    shutil.rmtree(path, ignore_errors=True)
    return path


def _sweep_doc(base, kind_table, save=False, model="3dof"):
    from sim_core.studies.sweep import spec_from_dict

    return spec_from_dict({"title": "study", "base": base, "kind": "footprint", "model": model,
                           "save_telemetry": save, "footprint": kind_table})


def study_footprint(out, workers=None):
    """Seed 000 Figures 8-9: L/D ~ 1.9 (alpha 18 deg, the vehicle's (L/D)max; Howe's L/D 2.0),
    the nominal eastward entry over the rotating Earth, 3dof."""
    from sim_core.studies.sweep import run_sweep

    plt = _plt()
    spec8 = _sweep_doc("nominal_3dof", {"alpha_deg": [18.0], "bank_deg": [0.0, 20.0, 40.0, 50.0, 60.0, 70.0]},
                       save=True)
    o8 = run_sweep(spec8, _fresh(out / "fig8_sweep"), workers=workers, progress=False)
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for r in o8.rows:
        tel = read_telemetry(out / "fig8_sweep" / "runs" / f"{r['run_id']:05d}" / "telemetry.csv")
        from sim_core.geometry import great_circle_ranges_nm

        dr = great_circle_ranges_nm(0.0, 0.0, 0.0, tel["lat_deg"], tel["lon_deg"], spec8.runs[0].scenario.earth.re_ft)[0]
        ax.plot(dr, tel["h_ft"] / 1000, lw=1, label=f"bank {r['bank_deg']:+.0f} deg")
    ax.set_xlabel("downrange, nmi")
    ax.set_ylabel("altitude, 1000 ft")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Figure 8: altitude vs downrange, alpha 18 deg (L/D 1.89), fixed banks", fontsize=9)
    p8 = _save(fig, out / "footprint_fig8_profiles.png")

    spec9 = _sweep_doc("nominal_3dof", {"alpha_deg": [18.0], "bank_deg": {"start": -85.0, "stop": 85.0, "step": 1.0}})
    o9 = run_sweep(spec9, _fresh(out / "fig9_sweep"), workers=workers, progress=False)
    fig, ax = plt.subplots(figsize=(8, 5))
    plot_footprint(ax, o9.rows, color_key="bank_deg")
    ax.plot(0, 0, "go", label="entry point")
    ax.legend(fontsize=8)
    ax.set_title(f"Figure 9: impact footprint, alpha 18 deg, bank -85..85 deg ({len(o9.rows)} runs)", fontsize=9)
    p9 = _save(fig, out / "footprint_fig9.png")
    dr = [r["downrange_nm"] for r in o9.rows]
    cr = [r["crossrange_nm"] for r in o9.rows]
    text9 = (f"{len(o9.rows)} runs in {o9.wall_s:.2f} s wall ({o9.ran / max(o9.wall_s, 1e-9):.0f} runs/s, includes the "
             f"pool start). Downrange {min(dr):.0f}-{max(dr):.0f} nmi, crossrange {min(cr):.0f} to {max(cr):.0f} nmi.")
    return [("Altitude vs downrange (seed 000 Figure 8)", "Each bank held from entry to the end (h 80,000 ft or V 2,500 ft/s); right banks only (left ones mirror them to within the Earth-rotation asymmetry).", p8),
            ("Impact footprint (seed 000 Figure 9)", text9, p9)], {"rows": o9.rows}


def study_betts(out, workers=None):
    from sim_core.studies.betts import OPTIMUM_LAT_DEG, OPTIMUM_LAT_QDOT70_DEG
    from sim_core.studies.sweep import load_spec, run_sweep

    o = run_sweep(load_spec("betts_footprint"), _fresh(out / "betts_sweep"), workers=workers, progress=False)
    rows = _wrapped_rows(o.rows)
    best = max(rows, key=lambda r: r["end_lat_deg"])
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 5))
    plot_footprint(ax, rows, color_key="bank_deg", line_key="alpha_deg")
    ax.axhline(OPTIMUM_LAT_DEG, color="k", ls="--", lw=1, label=f"Betts optimum {OPTIMUM_LAT_DEG} deg")
    ax.axhline(OPTIMUM_LAT_QDOT70_DEG, color="grey", ls=":", lw=1, label=f"with qdot <= 70: {OPTIMUM_LAT_QDOT70_DEG}")
    ax.plot(best["end_lon_deg"], best["end_lat_deg"], "k*", ms=14,
            label=f"best fixed: {best['end_lat_deg']:.2f} deg (a {best['alpha_deg']:g}, bank {best['bank_deg']:g})")
    ax.legend(fontsize=6, ncol=2)
    ax.set_title("Betts' Shuttle benchmark: fixed-alpha, fixed-bank footprint", fontsize=9)
    p = _save(fig, out / "betts_footprint.png")
    text = (f"{len(rows)} runs (alpha at the fit's breakpoints 12-45 deg x bank -85..0). Best final latitude "
            f"{best['end_lat_deg']:.3f} deg at alpha {best['alpha_deg']:g}, bank {best['bank_deg']:g}: ended by "
            f"{best['end_reason']} at t = {best['end_time_s']:.0f} s with h {best['end_h_ft']:.0f} ft, V {best['end_v_fps']:.0f} "
            f"ft/s, gamma {best['end_gamma_deg']:.2f} deg (Betts' end: 80,000 ft, 2,500 ft/s, -5 deg; we stop on altitude "
            f"or speed, whichever first). Betts' optimum {OPTIMUM_LAT_DEG} deg (t_f 2008.59 s) is the upper bound: "
            f"fixed controls reach {best['end_lat_deg'] / OPTIMUM_LAT_DEG * 100:.0f} % of it.")
    return [("Betts' benchmark footprint", text, p)], {"best": best}


def study_trfcs(out, workers=None):
    """Seed 001 Figure 3 (re-entry in the corridor), Figure 5 (uncontrolled skipping vs TRFCS)
    from the hybrid nominal_fixed and nominal runs, and Figure 6 (an energy-management
    footprint: lines of constant alpha and bank, temperature limit) from a 3dof sweep."""
    from sim_core.batch import run_batch, write_outputs
    from sim_core.scenario import load_scenario
    from sim_core.studies.sweep import run_sweep

    plt = _plt()
    runs = []
    for name in ("nominal_fixed", "nominal"):
        res = run_batch(load_scenario(name))
        write_outputs(res, out / name)
        runs.append((name, res.telemetry, res.summary))
    fig, ax = plt.subplots(figsize=(7.5, 5))
    plot_corridor(ax, [(f"{n} ({'alpha 35 fixed' if n == 'nominal_fixed' else 'TRFCS auto'})", t) for n, t, _ in runs],
                  runs[0][2])
    p3 = _save(fig, out / "trfcs_fig3_corridor.png")
    fig, axs = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for n, t, _ in runs:
        axs[0, 0].plot(t["t_s"], t["h_ft"] / 1000, label=n)
        axs[0, 1].plot(t["t_s"], t["Ts_R"], label=n)
        axs[1, 0].plot(t["t_s"], t["nz_g"], label=n)
        axs[1, 1].plot(t["t_s"], t["alpha_deg"], label=n)
    axs[0, 1].axhline(TS_LIMIT_R, color="r", ls=":", lw=1)
    for a, lab in zip(axs.flat, ("altitude, 1000 ft", "Ts, deg R", "nz, g", "alpha, deg")):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    for a in axs[1]:
        a.set_xlabel("time, s")
    fig.suptitle("Figure 5: uncontrolled (alpha 35 fixed) vs TRFCS automatic entry (hybrid)")
    p5 = _save(fig, out / "trfcs_fig5_skipping.png")

    spec = _sweep_doc("nominal_3dof", {"alpha_deg": [15.0, 20.0, 25.0, 30.0, 35.0, 45.0, 55.0],
                                       "bank_deg": [-60.0, -45.0, -30.0, -15.0, 0.0, 15.0, 30.0, 45.0, 60.0]})
    o = run_sweep(spec, _fresh(out / "fig6_sweep"), workers=workers, progress=False)
    fig, ax = plt.subplots(figsize=(8, 5.5))
    rows = _wrapped_rows(o.rows)
    for key, other, style in (("alpha_deg", "bank_deg", "-"), ("bank_deg", "alpha_deg", "--")):
        for value in sorted({r[key] for r in rows}):
            sel = sorted([r for r in rows if r[key] == value], key=lambda r: r[other])
            ax.plot([r["end_lon_deg"] for r in sel], [r["end_lat_deg"] for r in sel], style, lw=0.8,
                    color="C0" if key == "alpha_deg" else "C2")
            end = sel[-1] if key == "alpha_deg" else sel[0]
            ax.annotate(f"{'a' if key == 'alpha_deg' else 'mu'} {value:g}", (end["end_lon_deg"], end["end_lat_deg"]),
                        fontsize=6, color="C0" if key == "alpha_deg" else "C2")
    sc = ax.scatter([r["end_lon_deg"] for r in rows], [r["end_lat_deg"] for r in rows],
                    c=[r["peak_Ts_R"] for r in rows], cmap="inferno", s=22, zorder=3)
    plt.colorbar(sc, ax=ax, label=f"peak Ts, deg R (limit {TS_LIMIT_R:.0f})")
    ax.set_xlabel("end longitude, deg")
    ax.set_ylabel("end latitude, deg")
    ax.grid(alpha=0.3)
    ax.set_title("Figure 6: energy-management footprint, lines of constant alpha (solid) and bank mu (dashed)", fontsize=9)
    p6 = _save(fig, out / "trfcs_fig6_footprint.png")
    s_fixed, s_auto = runs[0][2], runs[1][2]

    def peaks(s):
        pk = s["peaks"]
        return (f"Ts {pk['Ts_R']['value']:.0f} R, nz {pk['nz_g']['value']:.2f} g, qbar {pk['qbar_psf']['value']:.0f} psf, "
                f"end {s['end_reason']} at {s['end_time_s']:.0f} s, DR err {s['final']['dr_err_nm']:.1f} nmi")

    text = f"nominal_fixed: {peaks(s_fixed)}. nominal (TRFCS): {peaks(s_auto)}."
    return [("Entry corridor (seed 001 Figure 3)", text, p3), ("Skipping vs TRFCS (seed 001 Figure 5)", "", p5),
            ("Energy-management footprint (seed 001 Figure 6)", f"{len(rows)} 3dof runs; colour = peak stagnation temperature ("
             f"{sum(r['peak_Ts_R'] > TS_LIMIT_R for r in rows)} of them peak above the {TS_LIMIT_R:.0f} R limit; "
             f"range {min(r['peak_Ts_R'] for r in rows):.0f}-{max(r['peak_Ts_R'] for r in rows):.0f} R).", p6)], {}


STUDIES = {
    "howe_rk4_precision": study_rk4_precision,
    "howe_energy_constraint": study_energy_constraint,
    "computing_delay": study_computing_delay,
    "footprint": study_footprint,
    "betts": study_betts,
    "trfcs": study_trfcs,
}


def report_study(name, out_dir):
    if name not in STUDIES:
        raise ValueError(f"--study: unknown study {name!r} (one of {', '.join(STUDIES)})")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sections, _ = STUDIES[name](out)
    return _write_md(out, f"Study {name}", sections)


__all__ = ["STUDIES", "corridor_lines", "report_dir", "report_run", "report_study", "report_sweep", "os"]
