"""Sweeps: a family of batch runs from one spec, flown in parallel, one results row per run.

A spec (TOML, see docs/studies.md and assets/sweeps/) is a base scenario plus one kind:

- ``footprint``: bank angle and/or alpha swept with the attitude held (control mode fixed) -
  Howe's repetitive-operation footprint (seed 000, Figures 8-9);
- ``grid``: the Cartesian product of value lists, one list per scenario key
  (``"initial.flight_path_deg" = [...]``);
- ``monte_carlo``: N runs whose dispersed keys are drawn, all up front, from
  ``numpy.random.default_rng(seed)`` (normal ``sigma`` or uniform ``half_width`` about the
  base value, or about ``mean`` when given).

Every run's scenario document is built and validated (``scenario_from_dict``) before anything
flies, so a bad spec refuses at once and writes nothing. Runs are flown by ``run_batch`` in
worker processes (``concurrent.futures.ProcessPoolExecutor``, all cores by default) or on an
existing Dask distributed cluster (``scheduler="tcp://HOST:PORT"``). Each finished row is
appended to ``DIR/results.csv`` and flushed, so an interrupted sweep keeps what it finished;
running again with the same spec skips the run ids already there. At the end the table is
rewritten sorted by run id (atomically): the final file does not depend on the order in which
workers finished, nor on how many there were.

Distances: ``downrange_nm`` / ``crossrange_nm`` are measured on the sphere of the run's
equatorial radius from the initial point, along and across the initial great circle (the
initial heading); crossrange is positive to the left of the initial track (north for an
eastward start). Latitudes are geocentric, longitudes Earth-relative.
"""

from __future__ import annotations

import copy
import csv
import hashlib
import itertools
import json
import math
import os
import tempfile
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sim_core import variables as C
from sim_core.geometry import great_circle_point_rad, great_circle_ranges_nm  # noqa: F401 (public here too)
from sim_core.resources import SWEEPS_DIR
from sim_core.scenario import ScenarioError, read_toml, resolve_scenario_path, resolve_toml_path, scenario_from_dict
from sim_core.schemas.base import validate
from sim_core.schemas.sweep import KINDS, MAX_RUNS, MODELS, SweepFile  # noqa: F401 (MODELS: public here too)
from sim_core.tables import read_csv
from sim_core.units import FT_PER_NM

# the most runs sent to a worker at once: a chunk's 3dof runs fly as one vectorized fan, whose
# cost per run falls with its width (per run: 0.9 ms at 12 runs, 0.3 ms at 128, 0.2 ms at 512)
FAN_CHUNK = 256

# results.csv columns after run_id and the input columns (which depend on the spec)
OUTPUT_COLUMNS = (
    "end_reason", "end_time_s", "end_lat_deg", "end_lon_deg", "end_h_ft", "end_v_fps", "end_gamma_deg",
    "downrange_nm", "crossrange_nm",
    "peak_Ts_R", "peak_nz_g", "peak_qbar_psf", "peak_qdot_btu_ft2s",
    "final_rtg_nm", "final_crtg_nm", "final_dr_err_nm", "final_cr_err_nm",
)


class SweepError(ValueError):
    """A spec that cannot be swept; the message names the key and the reason."""


@dataclass
class Run:
    run_id: int
    inputs: dict  # column name -> value (the swept keys)
    doc: dict  # the full scenario document of this run
    scenario: object = None  # doc validated (sim_core.scenario.Scenario): what the workers fly


@dataclass
class SweepSpec:
    name: str
    kind: str
    model: str
    save_telemetry: bool
    input_columns: tuple
    runs: list = field(default_factory=list)
    fingerprint: str = ""

    @property
    def columns(self):
        return ("run_id",) + tuple(self.input_columns) + OUTPUT_COLUMNS


# ------------------------------------------------------------------------------------------------
# Spec parsing: everything is checked before a single run flies
# ------------------------------------------------------------------------------------------------

def _values(value):
    """The values of a list or a range {start, stop, step | n} (stop included), as validated and
    bounded by the spec's schema (sim_core/schemas/sweep.py)."""
    if isinstance(value, list):
        return [float(v) for v in value]
    if value.n is not None:
        return [float(v) for v in np.linspace(value.start, value.stop, value.n)]
    return [value.start + i * value.step for i in range(value.count())]


def _split_key(where, dotted):
    parts = dotted.split(".")
    if len(parts) != 2 or not all(parts):
        raise SweepError(f"{where}: key {dotted!r} must be SECTION.KEY, e.g. \"initial.flight_path_deg\"")
    return parts


def _get(doc, dotted):
    section, key = dotted.split(".")
    return doc.get(section, {}).get(key)


def _set(doc, dotted, value):
    section, key = dotted.split(".")
    table = doc.setdefault(section, {})
    if not isinstance(table, dict):
        raise SweepError(f"{dotted}: [{section}] of the base scenario is not a table")
    table[key] = value


def _load_base(spec_doc, spec_dir):
    base = spec_doc.get("base")
    if base is None:
        raise SweepError("base: missing (a scenario name, a path, or an inline table)")
    if isinstance(base, str):
        path = Path(base)
        if not path.is_absolute() and spec_dir is not None and (spec_dir / path).is_file():
            path = spec_dir / path
        try:
            path = resolve_scenario_path(path if path.is_file() else base)
        except ScenarioError:
            raise SweepError(f"base: no scenario {base!r} (a file, or a name in assets/scenarios/)") from None
        try:
            doc = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise SweepError(f"base: {path.name} is not valid TOML: {exc}") from None
        return doc, path.stem
    if isinstance(base, dict):
        return copy.deepcopy(base), str(base.get("title", "inline"))
    raise SweepError(f"base: must be a scenario name or an inline table (got {base!r})")


def _footprint_runs(table, base):
    if table.bank_deg is None and table.alpha_deg is None:
        raise SweepError("footprint: give bank_deg and/or alpha_deg")
    ini = base.get("initial", {})
    banks = _values(table.bank_deg) if table.bank_deg is not None else [float(ini.get("bank_deg", 0.0))]
    alphas = _values(table.alpha_deg) if table.alpha_deg is not None else [float(ini.get("alpha_deg", 0.0))]
    if len(alphas) * len(banks) > MAX_RUNS:
        raise SweepError(f"footprint: {len(alphas) * len(banks):,} runs; at most {MAX_RUNS:,}")
    columns = ("alpha_deg", "bank_deg")
    combos = [{"alpha_deg": a, "bank_deg": b} for a in alphas for b in banks]

    def apply(doc, inputs):
        # the 3dof model holds [initial]'s attitude; the hybrid's fixed mode holds [control]'s
        for key in columns:
            _set(doc, f"initial.{key}", inputs[key])
            _set(doc, f"control.{key}", inputs[key])
        _set(doc, "control.mode", "fixed")

    return columns, combos, apply


def _grid_runs(table, base):
    if not table:
        raise SweepError("grid: give at least one \"SECTION.KEY\" = [values]")
    lists = {}
    for dotted, value in table.items():
        _split_key(f"grid.{dotted}", dotted)
        lists[dotted] = _values(value)
    if math.prod(len(v) for v in lists.values()) > MAX_RUNS:
        raise SweepError(f"grid: {math.prod(len(v) for v in lists.values()):,} runs; at most {MAX_RUNS:,}")
    columns = tuple(lists)
    combos = [dict(zip(columns, values)) for values in itertools.product(*lists.values())]

    def apply(doc, inputs):
        for dotted, value in inputs.items():
            _set(doc, dotted, value)

    return columns, combos, apply


def _monte_carlo_runs(table, base):
    n, seed = table.n, table.seed
    laws = []
    for dotted, law in table.dispersions.items():
        where = f"monte_carlo.dispersions.\"{dotted}\""
        _split_key(where, dotted)
        kind = "normal" if law.sigma is not None else "uniform"
        width = law.sigma if kind == "normal" else law.half_width
        if law.mean is not None:
            mean = law.mean
        else:
            mean = _get(base, dotted)
            if mean is None:
                defaults = {"dispersion.density_scale": 1.0, "dispersion.cl_scale": 1.0, "dispersion.cd_scale": 1.0,
                            "dispersion.tdot_sensor_bias_R_s": 0.0}
                if dotted not in defaults:
                    raise SweepError(f"{where}: the base scenario has no {dotted}; give mean")
                mean = defaults[dotted]
        if isinstance(mean, bool) or not isinstance(mean, (int, float)):
            raise SweepError(f"{where}.mean: must be a number (got {mean!r})")
        laws.append((dotted, kind, float(mean), float(width)))
    # all draws up front, in the spec's key order: run i's values never depend on scheduling
    rng = np.random.default_rng(seed)
    draws = np.empty((n, len(laws)))
    for j, (_, kind, mean, width) in enumerate(laws):
        draws[:, j] = mean + (rng.standard_normal(n) * width if kind == "normal" else rng.uniform(-width, width, n))
    columns = tuple(d for d, *_ in laws)
    combos = [{columns[j]: float(draws[i, j]) for j in range(len(columns))} for i in range(n)]

    def apply(doc, inputs):
        for dotted, value in inputs.items():
            _set(doc, dotted, value)

    return columns, combos, apply


_KIND_BUILDERS = {"footprint": _footprint_runs, "grid": _grid_runs, "monte_carlo": _monte_carlo_runs}


def spec_from_dict(spec_doc: dict, name="sweep", spec_dir: Path | None = None) -> SweepSpec:
    """Parse and validate a sweep spec: every run's scenario is checked here."""
    if not isinstance(spec_doc, dict):
        raise SweepError("spec: must be a TOML table")
    f, errors = validate(SweepFile, spec_doc)
    if errors:
        raise SweepError("\n".join(errors))
    kind = f.kind
    others = [k for k in KINDS if k != kind and k in spec_doc]
    if others:
        raise SweepError(f"[{others[0]}]: this spec is of kind {kind!r}; remove [{others[0]}]")
    table = getattr(f, kind)
    if table is None:
        raise SweepError(f"[{kind}]: section missing")
    model = f.model or "3dof"
    save = bool(f.save_telemetry)
    base, base_name = _load_base(spec_doc, spec_dir)
    if not isinstance(base, dict):
        raise SweepError("base: must be a table")
    base.setdefault("run", {})
    if not isinstance(base["run"], dict):
        raise SweepError("base: [run] must be a table")
    base["run"]["model"] = model
    if model == "3dof" and kind != "footprint" and isinstance(base.get("control"), dict):
        if base["control"].get("mode", "auto") != "fixed":
            # a closed-loop base flown digital-only: hold its initial attitude
            base["control"] = {"mode": "fixed"}
    columns, combos, apply = _KIND_BUILDERS[kind](table, base)
    runs, errors = [], []
    for i, inputs in enumerate(combos):
        doc = copy.deepcopy(base)
        apply(doc, inputs)
        doc["title"] = f"{spec_doc.get('title', name)}_{i:05d}"
        try:
            scenario = scenario_from_dict(doc, name=doc["title"])
        except (ScenarioError, ValueError) as exc:
            first = str(exc).splitlines()[0]
            errors.append(f"run {i} ({', '.join(f'{k} = {v:g}' for k, v in inputs.items())}): {first}")
            if len(errors) >= 5:
                break
            continue
        runs.append(Run(i, inputs, doc, scenario))
    if errors:
        raise SweepError("\n".join(errors))
    fingerprint = hashlib.sha256(json.dumps(
        {"kind": kind, "model": model, "runs": [r.doc for r in runs]}, sort_keys=True, default=str
    ).encode()).hexdigest()[:16]
    return SweepSpec(name=str(spec_doc.get("title", name)), kind=kind, model=model, save_telemetry=save,
                     input_columns=columns, runs=runs, fingerprint=fingerprint)


def resolve_spec_path(path_or_name) -> Path:
    return resolve_toml_path(path_or_name, SWEEPS_DIR, SweepError, "spec", " (a path, or a name in assets/sweeps/)")


def load_spec(path_or_name) -> SweepSpec:
    path = resolve_spec_path(path_or_name)
    return spec_from_dict(read_toml(path, "spec", SweepError), name=path.stem, spec_dir=path.parent)


# ------------------------------------------------------------------------------------------------
# One run (in a worker)
# ------------------------------------------------------------------------------------------------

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


def _scenario_of(run_id, doc_or_scenario):
    """A work item's scenario: given validated (a Run's), or validated here from its document."""
    if isinstance(doc_or_scenario, dict):
        return scenario_from_dict(doc_or_scenario, name=doc_or_scenario.get("title", f"run{run_id}"))
    return doc_or_scenario


def fly_run(run_id: int, doc, keep_rows: bool = False):
    """Worker entry: (run_id, output dict, telemetry rows or None, summary) of one run, given
    its scenario document or its validated Scenario. Calls run_batch; pure apart from numba's
    cache, so any process gives the same row."""
    from sim_core.batch import run_batch

    scenario = _scenario_of(run_id, doc)
    result = run_batch(scenario)
    return run_id, result_row(scenario, result), (result.rows if keep_rows else None), result.summary


def _fly_chunk(items, keep_rows):
    """Worker entry for a chunk of runs. Without telemetry, the 3dof runs without events fly in
    fans (sim_core.digital.fan: one vectorized flight for all the runs sharing frame, stops and
    vehicle); the others, and every run when telemetry is kept, fly one by one in run_batch.
    The results are the same either way to within 1e-9 (tests/digital/test_fan.py and
    tests/studies/test_sweep.py::test_rows_flown_with_telemetry_agree_with_the_fan_rows)."""
    if keep_rows:
        return [fly_run(i, d, keep_rows) for i, d in items]
    from sim_core.studies.fan_runs import fan_key, fly_scenarios

    out = {}
    groups = {}
    for i, d in items:
        scenario = _scenario_of(i, d)
        key = fan_key(scenario)
        if key is None:
            out[i] = fly_run(i, scenario)
        else:
            groups.setdefault(key, []).append((i, scenario))
    for group in groups.values():
        wall0 = time.perf_counter()
        ends = fly_scenarios([sc for _, sc in group])
        wall_s = (time.perf_counter() - wall0) / len(group)
        for (i, scenario), end in zip(group, ends):
            row = fan_result_row(scenario, end)
            summary = {"scenario": scenario.name, "model": scenario.model, "engine": "fan",
                       "end_reason": row["end_reason"], "end_time_s": row["end_time_s"], "wall_time_s": wall_s}
            out[i] = (i, row, None, summary)
    return [out[i] for i, _ in items]


# ------------------------------------------------------------------------------------------------
# The results table
# ------------------------------------------------------------------------------------------------

def _cell(value):
    if isinstance(value, str):
        return value
    return repr(float(value))


def _row_cells(spec, run: Run, out: dict):
    return [str(run.run_id)] + [_cell(run.inputs[c]) for c in spec.input_columns] + [_cell(out[c]) for c in OUTPUT_COLUMNS]


def read_results(path) -> list[dict]:
    """results.csv as a list of dicts (numbers as floats, run_id as int, end_reason as str).
    A torn last line (a kill mid-write) is set aside, to be flown again; a malformed row is an
    error naming the file and line (sim_core.tables), never dropped."""
    path = Path(path)
    if path.stat().st_size == 0:
        return []
    return read_csv(path, text_columns=("end_reason",), int_columns=("run_id",), allow_torn_last_line=True).rows()


def _read_header(path):
    with open(path, newline="") as f:
        first = f.readline()
    return tuple(next(csv.reader([first]))) if first.endswith("\n") else None


def _write_sorted(spec, path, rows):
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


# ------------------------------------------------------------------------------------------------
# Executors
# ------------------------------------------------------------------------------------------------

def _chunks(items, size):
    for i in range(0, len(items), size):
        yield items[i:i + size]


def _iter_process_pool(work, keep_rows, workers, chunk):
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(_fly_chunk, c, keep_rows) for c in _chunks(work, chunk)]
        try:
            for fut in as_completed(futures):
                yield from fut.result()
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise


def _iter_serial(work, keep_rows, chunk=FAN_CHUNK):
    for c in _chunks(work, chunk):
        yield from _fly_chunk(c, keep_rows)


def _iter_dask(work, keep_rows, scheduler, chunk):
    try:
        from dask.distributed import Client, as_completed as dask_as_completed
    except ImportError:
        raise SweepError("--scheduler: dask.distributed is not installed (pip install '.[dask]')") from None
    client = scheduler if not isinstance(scheduler, str) else Client(scheduler)
    try:
        futures = [client.submit(_fly_chunk, c, keep_rows, pure=False) for c in _chunks(work, chunk)]
        try:
            for fut in dask_as_completed(futures):
                yield from fut.result()
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        if isinstance(scheduler, str):
            client.close()


@dataclass
class SweepOutcome:
    out_dir: Path
    rows: list
    ran: int
    skipped: int
    wall_s: float


def run_sweep(spec: SweepSpec, out_dir, *, workers: int | None = None, scheduler=None, serial=False,
              resume: bool = True, progress: bool = True, chunk: int | None = None) -> SweepOutcome:
    """Fly every run of ``spec`` not yet in ``out_dir/results.csv``; returns the sorted table.

    ``workers``: process-pool size (all cores by default); ``scheduler``: a Dask scheduler
    address (or a ``dask.distributed.Client``) instead of the pool; ``serial``: in this process.
    ``resume`` (default True): an existing results.csv of the same spec is continued; with
    False an existing one is refused rather than overwritten.
    """
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise SweepError(f"--out: {str(out_dir)!r} exists and is not a folder")
    out_dir.mkdir(parents=True, exist_ok=True)
    results = out_dir / "results.csv"
    meta_path = out_dir / "sweep.json"
    done = {}
    if results.exists():
        if not resume:
            raise SweepError(f"--out: {results} exists (resume it, or choose another folder)")
        header = _read_header(results)
        if header is not None and header != spec.columns:
            raise SweepError(f"--resume: {results} has other columns than this spec; choose another folder")
        if meta_path.exists():
            old = json.loads(meta_path.read_text()).get("fingerprint")
            if old and old != spec.fingerprint:
                raise SweepError(f"--resume: {out_dir} holds a different sweep (spec changed); choose another folder")
        done = {r["run_id"]: r for r in read_results(results)}
        # rewrite clean (drops a torn last line) before appending
        _write_sorted(spec, results, list(done.values()))
    else:
        with open(results, "w", newline="") as f:
            csv.writer(f, lineterminator="\n").writerow(spec.columns)
    meta = {"title": spec.name, "kind": spec.kind, "model": spec.model, "runs": len(spec.runs),
            "fingerprint": spec.fingerprint, "input_columns": list(spec.input_columns),
            "save_telemetry": spec.save_telemetry}
    meta_path.write_text(json.dumps(meta, indent=2) + "\n")

    by_id = {r.run_id: r for r in spec.runs}
    todo = [(r.run_id, r.scenario or r.doc) for r in spec.runs if r.run_id not in done]
    keep = spec.save_telemetry
    if workers is None:
        workers = os.cpu_count() or 1
    if chunk is None:
        # a few chunks per worker: small enough to balance, big enough that IPC is cheap
        chunk = max(1, min(FAN_CHUNK, len(todo) // (4 * max(1, workers)) or 1))
    if serial or (scheduler is None and workers <= 1):
        source = _iter_serial(todo, keep)
    elif scheduler is not None:
        source = _iter_dask(todo, keep, scheduler, chunk)
    else:
        source = _iter_process_pool(todo, keep, workers, chunk)

    bar = None
    if progress and todo:
        try:
            from tqdm import tqdm
            bar = tqdm(total=len(spec.runs), initial=len(done), unit="run", desc=spec.name, smoothing=0.1)
        except ImportError:
            bar = None
    wall0 = time.perf_counter()
    new = []
    try:
        with open(results, "a", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            for run_id, out, rows, summary in source:
                run = by_id[run_id]
                if keep and rows is not None:
                    from sim_core.batch import BatchResult, write_outputs
                    write_outputs(BatchResult(None, rows, summary), out_dir / "runs" / f"{run_id:05d}")
                w.writerow(_row_cells(spec, run, out))
                f.flush()  # an interrupted sweep keeps every finished row
                row = {"run_id": run_id, **run.inputs, **out}
                new.append(row)
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    wall_s = time.perf_counter() - wall0
    table = _write_sorted(spec, results, list(done.values()) + [
        {k: (v if isinstance(v, str) else float(v)) if k != "run_id" else v for k, v in r.items()} for r in new])
    meta.update({"last_wall_time_s": wall_s, "last_ran": len(new), "skipped": len(done)})
    meta_path.write_text(json.dumps(meta, indent=2) + "\n")
    return SweepOutcome(out_dir, table, len(new), len(done), wall_s)
