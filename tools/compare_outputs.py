#!/usr/bin/env python3
"""Record every output of a set of runs, then compare a later tree's outputs with it to the bit.

    python tools/compare_outputs.py record DIR     fly the cases with this tree, write DIR
    python tools/compare_outputs.py compare DIR    fly them again (into a temporary folder) and
                                                   compare, file by file; exit 1 on a difference

A refactoring that must not change behaviour records DIR on the commit before it and compares
after. The cases (CASES below) cover the batch runner (3dof, hybrid, scripted events, a sphere),
the replay of a journal, sweeps (3dof fans, 3dof runs kept with their telemetry, hybrid runs)
and the reports (report.md of a run, a sweep and two studies). Compared byte for byte: telemetry.csv, telemetry.parquet's
table (schema, metadata and every value; the file's own bytes carry the writer's version),
dump.txt, results.csv, each run's files of a sweep. Compared as JSON after removing what depends
on the wall clock or the checkout (wall_time_s, times_real_time, wall_s, created_utc, software,
last_wall_time_s): summary.json, journal.jsonl (every line, the state hashes included),
sweep.json. The journal header's asset digests are compared as _asset_digests says.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sim_core.recorder import without_schema_line  # noqa: E402

# wall-clock and checkout fields: they differ between any two runs of the same tree
VOLATILE = {"wall_time_s", "times_real_time", "wall_s", "created_utc", "software", "last_wall_time_s"}

BATCH_CASES = ("nominal_3dof", "nominal", "training_guidance_frozen", "nesc_06_sphere_drag_rotating",
               "nesc_02_tumbling_brick", "betts_shuttle_fixed")

SMALL_SWEEPS = {
    # a 3dof footprint: flown in fans (sim_core.digital.fan)
    "fan_footprint.toml": """
title = "fan_footprint"
base = "nominal_3dof"
kind = "footprint"
model = "3dof"
[footprint]
bank_deg = { start = -60.0, stop = 60.0, step = 30.0 }
alpha_deg = [25.0, 35.0]
""",
    # a 3dof Monte Carlo, saved telemetry: flown one by one through run_batch
    "mc_3dof_saved.toml": """
title = "mc_3dof_saved"
base = "nominal_3dof"
kind = "monte_carlo"
model = "3dof"
save_telemetry = true
[monte_carlo]
n = 4
seed = 3
[monte_carlo.dispersions]
"initial.flight_path_deg" = { sigma = 0.05 }
"dispersion.density_scale" = { half_width = 0.05 }
""",
    # hybrid runs of a grid
    "grid_hybrid.toml": """
title = "grid_hybrid"
base = "nominal"
kind = "grid"
model = "hybrid"
[grid]
"initial.flight_path_deg" = [-1.1, -1.3]
""",
}


def _clean(value):
    if isinstance(value, dict):
        out = {k: _clean(v) for k, v in value.items() if k not in VOLATILE}
        if isinstance(out.get("replay_of"), str):  # a path under the output folder: its tail
            out["replay_of"] = "/".join(Path(out["replay_of"]).parts[-3:])
        return out
    if isinstance(value, list):
        return [_clean(v) for v in value]
    return value


def _json_text(path: Path) -> str:
    return json.dumps(_clean(json.loads(path.read_text())), sort_keys=True, indent=1)


def _asset_digests(header: dict) -> dict:
    """The journal names each asset file by its sha256. An asset that only gained a ``#:schema``
    line (a comment: the parsed file is the same) is named by the digest of the file without
    it, so the journals of before and after compare equal; any other edit still differs."""
    out = {}
    for key, digest in header.get("assets", {}).items():
        path = ROOT / key
        if digest and path.is_file():
            data = path.read_bytes()
            if digest == hashlib.sha256(data).hexdigest():
                digest = hashlib.sha256(without_schema_line(data)).hexdigest()
        out[key] = digest
    return out


def _journal_text(path: Path) -> str:
    lines = []
    for line in path.read_text().splitlines():
        record = json.loads(line)
        if record.get("type") == "header":
            record["assets"] = _asset_digests(record)
        lines.append(json.dumps(_clean(record), sort_keys=True))
    return "\n".join(lines)


def _parquet_text(path: Path) -> str:
    import pyarrow.parquet as pq

    t = pq.read_table(path)
    h = hashlib.sha256()
    h.update(str(t.schema).encode())
    h.update(repr(t.schema.metadata).encode())
    for f in t.schema:
        h.update(repr(f.metadata).encode())
    for col in t.columns:
        h.update(repr(col.to_pylist()).encode())
    return f"parquet rows={t.num_rows} sha256={h.hexdigest()}\n"


def _normalized(path: Path) -> bytes:
    """What is compared of one output file."""
    if path.name == "journal.jsonl":
        return _journal_text(path).encode()
    if path.suffix == ".json":
        return _json_text(path).encode()
    if path.suffix == ".parquet":
        return _parquet_text(path).encode()
    return path.read_bytes()


def _run(args, cwd):
    proc = subprocess.run([sys.executable, str(ROOT / "run_sim.py"), *args], cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(args)}: exit {proc.returncode}\n{proc.stderr}")
    return proc.stdout


def _reports(out: Path):
    """report.md of a batch folder, a sweep folder and the two orbit studies (their numbers are
    in the text); the figures are not compared (matplotlib's pixels depend on its version)."""
    _run(["report", str(out / "batch" / "nominal"), "--out", str(out / "report" / "nominal")], ROOT)
    _run(["report", str(out / "sweep" / "fan_footprint"), "--out", str(out / "report" / "fan_footprint")], ROOT)
    for study in ("howe_rk4_precision", "howe_energy_constraint"):
        _run(["report", "--study", study, "--out", str(out / "report" / study)], ROOT)
    for png in (out / "report").rglob("*.png"):
        png.unlink()


def record(out: Path):
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    work = Path(tempfile.mkdtemp(prefix="compare-outputs-"))
    try:
        for name in BATCH_CASES:
            _run(["batch", name, "--out", str(out / "batch" / name)], ROOT)
        _run(["replay", str(out / "batch" / "training_guidance_frozen" / "journal.jsonl"),
              "--out", str(out / "replay" / "training_guidance_frozen")], ROOT)
        _run(["replay", str(out / "batch" / "nominal_3dof" / "journal.jsonl"),
              "--out", str(out / "replay" / "nominal_3dof")], ROOT)
        for fname, text in SMALL_SWEEPS.items():
            spec = work / fname
            spec.write_text(text)
            _run(["sweep", str(spec), "--out", str(out / "sweep" / spec.stem), "--workers", "1", "--no-progress"], ROOT)
        _run(["sweep", "grid_entry_corridor", "--out", str(out / "sweep" / "grid_entry_corridor"),
              "--workers", "2", "--no-progress"], ROOT)
        _reports(out)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _files(folder: Path):
    return sorted(p.relative_to(folder) for p in folder.rglob("*") if p.is_file())


def compare(baseline: Path) -> int:
    fresh = Path(tempfile.mkdtemp(prefix="compare-outputs-fresh-"))
    try:
        record(fresh / "out")
        a, b = _files(baseline), _files(fresh / "out")
        problems = []
        for missing in sorted(set(a) - set(b)):
            problems.append(f"{missing}: in the baseline, not written now")
        for extra in sorted(set(b) - set(a)):
            problems.append(f"{extra}: written now, not in the baseline")
        same = 0
        for rel in sorted(set(a) & set(b)):
            if _normalized(baseline / rel) != _normalized(fresh / "out" / rel):
                problems.append(f"{rel}: differs")
            else:
                same += 1
        for p in problems:
            print(f"DIFF {p}")
        print(f"{same} files identical, {len(problems)} differences ({len(a)} in the baseline)")
        return 1 if problems else 0
    finally:
        shutil.rmtree(fresh, ignore_errors=True)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2 or argv[0] not in ("record", "compare"):
        print(__doc__, file=sys.stderr)
        return 2
    folder = Path(argv[1]).resolve()
    if argv[0] == "record":
        record(folder)
        print(f"recorded {len(_files(folder))} files -> {folder}")
        return 0
    return compare(folder)


if __name__ == "__main__":
    sys.exit(main())
