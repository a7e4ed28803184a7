"""Sweeps: a family of batch runs from one spec, flown in parallel, one results row per run.

The spec and its runs are sim_core/studies/sweep_spec.py (kinds ``footprint``, ``grid``,
``monte_carlo``: docs/studies.md), where they fly sweep_executors.py, the results table
sweep_results.py; this module runs a sweep through the three (``run_sweep``) and keeps every
public name of the three importable from here.

Runs are flown by ``run_batch`` (or, 3dof without events, in vectorized fans) in worker
processes (``concurrent.futures.ProcessPoolExecutor``, all cores by default) or on an
existing Dask distributed cluster (``scheduler="tcp://HOST:PORT"``). Each finished row is
appended to ``DIR/results.csv`` and flushed, so an interrupted sweep keeps what it finished;
running again with the same spec skips the run ids already there. At the end the table is
rewritten sorted by run id (atomically): the final file does not depend on the order in which
workers finished, nor on how many there were.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import dataclass
from pathlib import Path

from sim_core.geometry import great_circle_point_rad, great_circle_ranges_nm
from sim_core.schemas.sweep import KINDS, MAX_RUNS, MODELS, SweepFile
from sim_core.studies.sweep_executors import FAN_CHUNK, fly_all, fly_chunk, fly_run, require_dask
from sim_core.studies.sweep_results import (OUTPUT_COLUMNS, fan_result_row, read_header, read_results, result_row,
                                            row_cells, write_sorted)
from sim_core.studies.sweep_spec import Run, SweepError, SweepSpec, load_spec, resolve_spec_path, spec_from_dict

# the public names of the sweep, wherever they are defined
__all__ = [
    "FAN_CHUNK", "KINDS", "MAX_RUNS", "MODELS", "OUTPUT_COLUMNS", "Run", "SweepError", "SweepFile", "SweepOutcome",
    "SweepSpec", "fan_result_row", "fly_chunk", "fly_run", "great_circle_point_rad", "great_circle_ranges_nm",
    "fly_all", "load_spec", "read_results", "resolve_spec_path", "result_row", "run_sweep", "spec_from_dict",
]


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
    if scheduler is not None and not serial:
        require_dask()
    if out_dir.exists() and not out_dir.is_dir():
        raise SweepError(f"--out: {str(out_dir)!r} exists and is not a folder")
    out_dir.mkdir(parents=True, exist_ok=True)
    results = out_dir / "results.csv"
    meta_path = out_dir / "sweep.json"
    done = {}
    if results.exists():
        if not resume:
            raise SweepError(f"--out: {results} exists (resume it, or choose another folder)")
        header = read_header(results)
        if header is not None and header != spec.columns:
            raise SweepError(f"--resume: {results} has other columns than this spec; choose another folder")
        if meta_path.exists():
            old = json.loads(meta_path.read_text()).get("fingerprint")
            if old and old != spec.fingerprint:
                raise SweepError(f"--resume: {out_dir} holds a different sweep (spec changed); choose another folder")
        done = {r["run_id"]: r for r in read_results(results)}
        # rewrite clean (drops a torn last line) before appending
        write_sorted(spec, results, list(done.values()))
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
    source = fly_all(todo, keep, workers=workers, scheduler=scheduler, serial=serial, chunk=chunk)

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
                w.writerow(row_cells(spec, run, out))
                f.flush()  # an interrupted sweep keeps every finished row
                row = {"run_id": run_id, **run.inputs, **out}
                new.append(row)
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    wall_s = time.perf_counter() - wall0
    table = write_sorted(spec, results, list(done.values()) + [
        {k: (v if isinstance(v, str) else float(v)) if k != "run_id" else v for k, v in r.items()} for r in new])
    meta.update({"last_wall_time_s": wall_s, "last_ran": len(new), "skipped": len(done)})
    meta_path.write_text(json.dumps(meta, indent=2) + "\n")
    return SweepOutcome(out_dir, table, len(new), len(done), wall_s)
