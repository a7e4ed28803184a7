"""The flight recorder: every run (batch now, live later) writes one run folder.

    journal.jsonl      written as it happens: a header line (the scenario as parsed TOML, the
                       software version and git commit), then one JSON object per input with
                       the frame and tick at which it took effect, every DUMP with the sha256 of
                       the whole machine state, and the end. Each line is flushed to the OS as
                       it is written, so a process killed (even SIGKILL) leaves a journal that
                       replays to its last line; fsync'd at the end.
    telemetry.parquet  one row per digital frame; the schema is the variable dictionary
    telemetry.csv      the same rows (the existing export: channel names as the header)
    dump.txt           the teletype print-out: TYTI title block and headings, DUMPs, results
    summary.json       end reason and time, peaks, final state, wall time

The last four are written at the end into a temporary folder and moved in, so none is ever
half-written; the journal is append-only and valid up to its last complete line. Journal format:
docs/modes.md.
"""

from __future__ import annotations

import datetime as _dt
import functools
import hashlib
import json
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from sim_core import __version__
from sim_core import variables as C
from sim_core.dos.timing import TICKS_PER_S
from sim_core.telemetry import mode_name, write_telemetry_csv

JOURNAL_VERSION = 2  # 2: the header states ticks_per_s (version 1 journals counted 1/2560 s ticks)
RUN_FILES = ("telemetry.parquet", "telemetry.csv", "dump.txt", "summary.json")
FLUSH_INTERVAL_S = 1.0


@functools.lru_cache(maxsize=1)
def software_version() -> dict:
    """sim_core.__version__ and, when the code is a git checkout, its commit and whether the
    working tree differs from it."""
    from sim_core.resources import checkout_root

    root = checkout_root()
    info = {"version": __version__, "git_commit": None, "git_dirty": None}
    if root is None:  # an installed package: a git repository around site-packages is not this code's
        return info
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=5)
        if commit.returncode == 0:
            info["git_commit"] = commit.stdout.strip()
            dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                                   capture_output=True, text=True, timeout=5)
            info["git_dirty"] = bool(dirty.stdout.strip()) if dirty.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        pass
    return info


def asset_paths(scenario) -> list:
    """The asset files a scenario's run reads: vehicle, control law, guidance profile,
    atmosphere table."""
    from sim_core.digital.atmosphere import ATMOSPHERE_TABLE_PATH
    from sim_core.machine import trfcs_path
    from sim_core.scenario import PROFILES_DIR
    from sim_core.vehicle import vehicle_path

    paths = []
    if scenario.vehicle.kind == "file":
        paths.append(vehicle_path(scenario.vehicle.file))
    if scenario.model == "hybrid":
        paths.append(trfcs_path(scenario.control.get("trfcs", "trfcs")))
    if scenario.profile != "none":
        paths.append(PROFILES_DIR / f"{scenario.profile}.csv")
    if scenario.atmosphere == "us1962":
        paths.append(ATMOSPHERE_TABLE_PATH)
    return [Path(p) for p in paths]


def asset_files(scenario) -> dict:
    """The asset files a scenario's run reads with the sha256 of each: the journal names the
    scenario by its TOML, which names these files, so replay can tell when one has changed
    since the run."""
    from sim_core.resources import asset_key

    return {asset_key(path): hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None
            for path in asset_paths(scenario)}


def without_schema_line(data: bytes) -> bytes:
    """A TOML file's bytes without its first line when that is a ``#:schema`` directive (a
    comment for TOML editors: the parsed file is the same)."""
    return data.split(b"\n", 1)[1] if data.startswith(b"#:schema ") else data


def changed_assets(scenario, recorded: dict) -> list:
    """The names of the asset files the journal's header (``recorded``: name -> sha256) gives
    that differ now. A file that only gained a ``#:schema`` first line since (the shipped files
    did, with their schemas) is the same file to the run: not changed."""
    from sim_core.resources import asset_key

    out = []
    for path in asset_paths(scenario):
        name = asset_key(path)
        if name not in recorded:
            continue
        data = path.read_bytes() if path.is_file() else None
        digests = set() if data is None else {hashlib.sha256(d).hexdigest() for d in (data, without_schema_line(data))}
        if recorded[name] not in (digests or {None}):
            out.append(name)
    return out


def _json_default(value):
    if isinstance(value, (_dt.date, _dt.time, _dt.datetime)):
        return value.isoformat()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {value!r}")


def dumps_line(record: dict) -> str:
    return json.dumps(record, default=_json_default, separators=(",", ":"), allow_nan=True)


# ----------------------------------------------------------------------------- telemetry files


def telemetry_schema():
    """The Parquet schema, from the variable dictionary: float64 channels with their unit and
    description as field metadata; ``mode`` as its name (string), as in the CSV."""
    import pyarrow as pa

    fields = []
    for v in C.VARIABLES:
        meta = {"unit": v.unit, "description": v.description, "display_min": repr(float(v.display_min)),
                "display_max": repr(float(v.display_max))}
        if v.limit_min is not None:
            meta["limit_min"] = repr(float(v.limit_min))
        if v.limit_max is not None:
            meta["limit_max"] = repr(float(v.limit_max))
        fields.append(pa.field(v.name, pa.string() if v.name == "mode" else pa.float64(), nullable=False,
                               metadata=meta))
    return pa.schema(fields, metadata={"source": "trfcs-sim telemetry", "version": __version__})


def telemetry_table(rows: np.ndarray):
    import pyarrow as pa

    columns = []
    for i, v in enumerate(C.VARIABLES):
        if v.name == "mode":
            columns.append(pa.array([mode_name(m) for m in rows[:, i]], type=pa.string()))
        else:
            columns.append(pa.array(np.ascontiguousarray(rows[:, i]), type=pa.float64()))
    return pa.Table.from_arrays(columns, schema=telemetry_schema())


def write_parquet(rows: np.ndarray, path: Path):
    import pyarrow.parquet as pq

    pq.write_table(telemetry_table(rows), path, compression="zstd")


def read_parquet(path: Path):
    import pyarrow.parquet as pq

    return pq.read_table(path)


# ------------------------------------------------------------------------------------ recorder


class Recorder:
    """Writes one run folder. ``entry`` journals a record (the executive calls it); ``finish``
    writes the other files at the end; ``close`` closes the journal (also after a failure)."""

    def __init__(self, out_dir, scenario, flush_interval_s: float = FLUSH_INTERVAL_S, branch: dict | None = None):
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        for name in RUN_FILES:  # an earlier run's files must not sit beside this run's journal
            path = self.out_dir / name
            if path.is_file():
                path.unlink()
        self.journal_path = self.out_dir / "journal.jsonl"
        self._f = open(self.journal_path, "w", encoding="utf-8")
        self._last_flush = time.monotonic()
        self.flush_interval_s = flush_interval_s
        self.lines = 0
        header = {"type": "header", "journal_version": JOURNAL_VERSION, "ticks_per_s": TICKS_PER_S,
                  "scenario": scenario.source,
                  "scenario_name": scenario.name, "software": software_version(),
                  "assets": asset_files(scenario),
                  "created_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
        if branch is not None:  # a branch of another run (sim_core.branching): parent, fork frame / tick / hash
            header["branch"] = branch
        self.entry(header, flush=True)

    def entry(self, record: dict, flush: bool = False):
        if self._f is None:
            return
        self._f.write(dumps_line(record) + "\n")
        self.lines += 1
        # every line goes to the OS at once (well inside "at least once a second of wall time";
        # a line costs far less than a frame): a SIGKILL loses nothing written. ``flush`` marks
        # the entries (DUMP, end) after which the journal must be complete; all are, already.
        self._f.flush()
        self._last_flush = time.monotonic()

    def finish(self, executive, summary: dict):
        """The run's files, atomically: written into a temporary folder, then moved in."""
        rows = executive.telemetry()
        tmp = Path(tempfile.mkdtemp(prefix=".partial-", dir=self.out_dir))
        try:
            write_parquet(rows, tmp / "telemetry.parquet")
            write_telemetry_csv(rows, tmp / "telemetry.csv")
            (tmp / "dump.txt").write_text("\n".join(executive.listing) + "\n")
            (tmp / "summary.json").write_text(json.dumps(summary, indent=2, default=_json_default) + "\n")
            for name in RUN_FILES:
                os.replace(tmp / name, self.out_dir / name)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def close(self):
        if self._f is not None:
            self._f.flush()
            try:
                os.fsync(self._f.fileno())
            except OSError:
                pass
            self._f.close()
            self._f = None


def read_journal(path) -> tuple[dict, list[dict], str | None]:
    """(header, entries, problem): the journal's complete lines; a last line cut short by a kill
    is dropped and named in ``problem``."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    lines = text.split("\n")
    problem = None
    if lines and lines[-1] == "":
        lines.pop()
    elif lines:
        problem = f"last line ({len(lines[-1])} characters) cut short: ignored"
        lines.pop()
    records = []
    for i, line in enumerate(lines):
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError as exc:
            if i == len(lines) - 1:
                problem = f"last line not valid JSON ({exc}): ignored"
                break
            raise ValueError(f"{path.name}: line {i + 1} is not valid JSON: {exc}") from None
    if not records or records[0].get("type") != "header":
        raise ValueError(f"{path.name}: not a journal (no header line)")
    return records[0], records[1:], problem
