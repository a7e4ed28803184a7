"""The debrief: the branches of one flight (a run and the runs forked from it, sim_core.branching)
side by side. Per branch: peak Ts, T, nz and qbar with their times, the time spent past each
limit of the variable dictionary, the miss at the end, the propellant used, the pilot's inputs
and one score (``SCORE_FORMULA``). The cockpit's /debrief page and ``run_sim.py report RUN_DIR``
both read it from the run folders; neither writes to them.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from sim_core import variables as C

PEAK_CHANNELS = ("Ts_R", "T_R", "nz_g", "qbar_psf")
LIMIT_CHANNELS = tuple(v.name for v in C.VARIABLES if v.limit_min is not None or v.limit_max is not None)
SCORE_FORMULA = ("score = miss_nm + 0.1 * (seconds past any limit, summed over the limited channels) "
                 "+ 10 * (propellant used / propellant at the start); lower is better")
PILOT_TYPES = ("input", "control")


def _header(run_dir: Path) -> dict:
    try:
        with open(run_dir / "journal.jsonl", encoding="utf-8") as f:
            return json.loads(f.readline() or "{}")
    except (OSError, ValueError):
        return {}


def parent_of(run_dir: Path) -> str | None:
    return (_header(run_dir).get("branch") or {}).get("parent")


def branch_family(run_dir) -> list[Path]:
    """The flight's tree as run folders beside ``run_dir``: its root (followed up through the
    parents found there) first, then every descendant, depth first, oldest child first."""
    run_dir = Path(run_dir).resolve()
    folder = run_dir.parent
    root, seen = run_dir, set()
    while True:
        parent = parent_of(root)
        if parent is None or parent in seen or not (folder / parent / "journal.jsonl").is_file():
            break
        seen.add(parent)
        root = folder / parent
    children: dict[str, list[Path]] = {}
    for d in sorted(p for p in folder.iterdir() if p.is_dir() and (p / "journal.jsonl").is_file()):
        parent = parent_of(d)
        if parent is not None:
            children.setdefault(parent, []).append(d)
    out, stack = [], [root]
    while stack:
        d = stack.pop()
        if d in out:
            continue
        out.append(d)
        stack.extend(sorted(children.get(d.name, []), key=lambda p: (p / "journal.jsonl").stat().st_mtime, reverse=True))
    return out


def _time_past(t, y, lo, hi) -> float:
    """Seconds of simulated time past the limits (each frame counted for its length)."""
    if len(t) < 2:
        return 0.0
    dt = np.diff(t)
    yy = y[:-1]
    past = np.zeros(len(dt), dtype=bool)
    if hi is not None:
        past |= yy > hi
    if lo is not None:
        past |= yy < lo
    return float(dt[past].sum())


def branch_metrics(run_dir) -> dict:
    """The debrief's row of one run folder (its telemetry.csv and journal.jsonl)."""
    from sim_core.telemetry import read_telemetry

    run_dir = Path(run_dir)
    header = _header(run_dir)
    branch = header.get("branch") or {}
    out = {"run": run_dir.name, "parent": branch.get("parent"), "fork_t_s": branch.get("fork_t_s"),
           "scenario": header.get("scenario_name")}
    if not (run_dir / "telemetry.csv").is_file():
        out["problem"] = "no telemetry.csv (the run has not been closed)"
        return out
    tel = read_telemetry(run_dir / "telemetry.csv")
    t = tel["t_s"]
    out["end_t_s"] = float(t[-1]) if len(t) else 0.0
    out["peaks"] = {}
    for name in PEAK_CHANNELS:
        y = tel.get(name)
        if y is None or not len(y) or not np.isfinite(y).any():
            continue
        i = int(np.nanargmax(np.abs(y)) if name == "nz_g" else np.nanargmax(y))
        out["peaks"][name] = {"value": float(y[i]), "t_s": float(t[i])}
    out["time_past_limit_s"] = {}
    for name in LIMIT_CHANNELS:
        v = C.BY_NAME[name]
        if name in tel:
            out["time_past_limit_s"][name] = _time_past(t, tel[name], v.limit_min, v.limit_max)
    dr, cr = float(tel["dr_err_nm"][-1]), float(tel["cr_err_nm"][-1])
    out["miss"] = {"dr_err_nm": dr, "cr_err_nm": cr, "miss_nm": math.hypot(dr, cr)}
    p0, p1 = float(tel["propellant_slug"][0]), float(tel["propellant_slug"][-1])
    out["propellant"] = {"start_slug": p0, "end_slug": p1, "used_slug": p0 - p1}
    own_from = int(branch.get("parent_entries", 0)) if branch else 0
    inputs = []
    with open(run_dir / "journal.jsonl", encoding="utf-8") as f:
        next(f, None)
        for i, line in enumerate(f):
            try:
                e = json.loads(line)
            except ValueError:
                break
            if i >= own_from and e.get("type") in PILOT_TYPES:
                inputs.append({"t_s": e["t_s"], "name": e.get("name", "control"), "value": e.get("value")})
    out["pilot_inputs"] = inputs
    past = sum(out["time_past_limit_s"].values())
    used = out["propellant"]["used_slug"] / p0 if p0 > 0 else 0.0
    out["score"] = out["miss"]["miss_nm"] + 0.1 * past + 10.0 * used
    return out


def compare_branches(run_dir) -> dict:
    family = branch_family(run_dir)
    return {"root": family[0].name if family else None, "score_formula": SCORE_FORMULA,
            "branches": [branch_metrics(d) for d in family]}


def branch_table_md(rows: list[dict]) -> str:
    head = ("| branch | parent, fork t | end t, s | peak Ts, R (t) | peak T, R (t) | peak nz, g (t) | peak qbar, psf (t) "
            "| past limits, s | miss, nmi | propellant used, slug | pilot inputs | score |")
    lines = [head, "|" + "---|" * 12]
    for r in rows:
        if "problem" in r:
            lines.append(f"| {r['run']} | {r['parent'] or '-'} | {r['problem']} |" + " |" * 9)
            continue
        pk = r["peaks"]
        cell = lambda n, fmt: f"{pk[n]['value']:{fmt}} ({pk[n]['t_s']:.0f})" if n in pk else "-"  # noqa: E731
        past = ", ".join(f"{k} {v:.0f}" for k, v in r["time_past_limit_s"].items() if v > 0) or "0"
        fork = f"{r['parent']} @ {r['fork_t_s']:g} s" if r["parent"] else "(root)"
        lines.append(f"| {r['run']} | {fork} | {r['end_t_s']:.0f} | {cell('Ts_R', '.0f')} | {cell('T_R', '.0f')} | "
                     f"{cell('nz_g', '.2f')} | {cell('qbar_psf', '.0f')} | {past} | {r['miss']['miss_nm']:.1f} | "
                     f"{r['propellant']['used_slug']:.3f} | {len(r['pilot_inputs'])} | {r['score']:.2f} |")
    return "\n".join(lines)


__all__ = ["LIMIT_CHANNELS", "PEAK_CHANNELS", "SCORE_FORMULA", "branch_family", "branch_metrics", "branch_table_md",
           "compare_branches"]
