"""Replay: re-fly a run from its journal alone, as fast as possible, checking it as it goes.

The scenario comes from the journal's header; every input is applied at the frame and tick the
journal says it took effect (the scenario's own [[events]] are not re-applied: they are in the
journal as inputs); every DUMP the replay types is compared with the journal's (frame, tick,
sha256 of the whole machine state) and so is the end. The first difference stops the replay with
a ``ReplayMismatch`` naming the frame and the channels (or, if no channel differs, the state
arrays) that differ. A journal without an end record (a run killed mid-flight) replays to its
last complete line.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

from sim_core.dos.mode_control import ModeError
from sim_core.dos.timing import TICKS_PER_S
from sim_core.dos.modes import Mode
from sim_core.recorder import changed_assets, read_journal
from sim_core.scenario import scenario_from_dict

INPUT_TYPES = ("button", "input", "control", "failure")


class ReplayMismatch(Exception):
    def __init__(self, message, frame=None, tick=None, channels=(), arrays=()):
        super().__init__(message)
        self.frame, self.tick = frame, tick
        self.channels, self.arrays = list(channels), list(arrays)


@dataclass
class ReplayResult:
    complete: bool  # the journal had its end record (and it matched)
    entries: int
    dumps_verified: int
    rows: int
    frame: int
    tick: int
    wall_s: float
    problem: str | None = None
    executive: object = field(default=None, repr=False)


def request_of(entry: dict) -> dict:
    """The input a journal entry records, as Executive.submit takes it."""
    kind = entry["type"]
    if kind == "refused":
        return dict(entry["request"])
    keys = {"button": ("button", "values", "hold_s"), "input": ("name", "value"), "control": ("value",),
            "failure": ("failure", "jet", "clear")}[kind]
    return {"kind": kind, **{k: entry[k] for k in keys if k in entry}}


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def journal_scenario(header, journal_path):
    """The scenario a journal's header records; ValueError if the journal counts other ticks than
    this machine (its frame and tick numbers would name other instants)."""
    journal_ticks = header.get("ticks_per_s", 2560)  # journals before version 2 counted 1/2560 s
    if journal_ticks != TICKS_PER_S:
        raise ValueError(f"{journal_path}: the journal counts ticks of 1/{journal_ticks} s, this machine "
                         f"1/{TICKS_PER_S} s: it was recorded by another version (see its header's software)")
    return scenario_from_dict(header["scenario"], name=header.get("scenario_name", "scenario"))


def _where(entry):
    return f"frame {entry['frame']} (tick {entry['tick']}, t = {entry['t_s']:.3f} s)"


def compare_state(expected: dict, got: dict, what: str):
    """Raise ReplayMismatch if a DUMP or end record of the replay differs from the journal's."""
    if (expected["frame"], expected["tick"]) != (got["frame"], got["tick"]):
        raise ReplayMismatch(f"{what}: the journal has it at {_where(expected)}, the replay at {_where(got)}",
                             frame=expected["frame"], tick=expected["tick"])
    if expected["state_sha256"] == got["state_sha256"]:
        return
    channels = [name for name, value in expected.get("values", {}).items()
                if not _same(value, got.get("values", {}).get(name))]
    channels += [f"input {name}" for name, value in expected.get("inputs", {}).items()
                 if not _same(value, got.get("inputs", {}).get(name))]
    arrays = [name for name, digest in expected.get("arrays", {}).items() if got.get("arrays", {}).get(name) != digest]
    def pair(n):
        table, key = ("inputs", n[6:]) if n.startswith("input ") else ("values", n)
        return f"{n} (journal {expected[table][key]!r}, replay {got.get(table, {}).get(key)!r})"

    detail = ", ".join(pair(n) for n in channels[:8])
    message = f"{what} at {_where(expected)}: state hash differs"
    if channels:
        message += f"; channels that differ: {detail}" + (f" and {len(channels) - 8} more" if len(channels) > 8 else "")
    if arrays:
        message += f"; state arrays that differ: {', '.join(arrays)}"
    raise ReplayMismatch(message, frame=expected["frame"], tick=expected["tick"], channels=channels, arrays=arrays)


def replay(journal_path, out_dir=None) -> ReplayResult:
    """Re-fly the journal; with ``out_dir``, write the replay's own run folder there (its
    telemetry is the original's, byte for byte, when the replay matches)."""
    from sim_core.telemetry import summarize
    from sim_core.executive import Executive
    from sim_core.recorder import Recorder

    header, entries, problem = read_journal(journal_path)
    scenario = journal_scenario(header, journal_path)
    changed = changed_assets(scenario, header.get("assets", {}))
    changed_note = (f" (asset files changed since the run: {', '.join(changed)})" if changed else "")
    recorder = Recorder(out_dir, scenario) if out_dir is not None else None
    wall0 = time.perf_counter()
    ex = Executive(scenario, recorder)
    expected_dumps = [e for e in entries if e["type"] == "dump"]
    verified = [0]

    def check_dump(record):
        k = verified[0]
        got = ex.entries[-1]  # the dump entry just journaled (frame, tick, values, hash)
        if k >= len(expected_dumps):
            if complete_expected:
                raise ReplayMismatch(f"DUMP at {_where(got)}: the journal has no DUMP here",
                                     frame=got["frame"], tick=got["tick"])
            return  # past the end of a cut-short journal
        exp = expected_dumps[k]
        if exp.get("periodic") != record["periodic"]:
            raise ReplayMismatch(f"DUMP at {_where(got)}: periodic = {record['periodic']} in the replay, "
                                 f"{exp.get('periodic')} in the journal", frame=got["frame"], tick=got["tick"])
        compare_state(exp, got, "DUMP")
        verified[0] += 1

    complete_expected = any(e["type"] == "end" for e in entries)
    ex.on_dump = check_dump
    complete = False
    try:
        for entry in entries:
            kind = entry["type"]
            if kind == "end":
                ex.run_to_end()
                if ex.mode != Mode.END:
                    raise ReplayMismatch(f"end: the journal's run ended at {_where(entry)}; the replay is in "
                                         f"{ex.mode.name} at tick {ex.tick}", frame=entry["frame"], tick=entry["tick"])
                compare_state(entry, ex.entries[-1], "end of run")
                complete = True
                break
            before = verified[0]
            if ex.mode == Mode.OP:
                ex.advance_until(entry["tick"])  # services the boundary it arrives at (queue, DUMP)
            if (ex.frame, ex.tick) != (entry["frame"], entry["tick"]):
                raise ReplayMismatch(f"{kind} entry at {_where(entry)}: the replay is at frame {ex.frame} tick "
                                     f"{ex.tick} ({ex.mode.name})", frame=entry["frame"], tick=entry["tick"])
            if kind == "dump":
                if entry.get("periodic"):
                    ex.service_boundary()
                    if verified[0] == before:
                        raise ReplayMismatch(f"periodic DUMP at {_where(entry)}: the replay typed none",
                                             frame=entry["frame"], tick=entry["tick"])
                else:
                    ex.press("DUMP")
            elif kind == "refused":
                try:
                    ex.submit(request_of(entry))
                except ModeError as exc:
                    if exc.messages != entry["reasons"]:
                        raise ReplayMismatch(f"refused input at {_where(entry)}: refused for {exc.messages}, "
                                             f"the journal says {entry['reasons']}", frame=entry["frame"],
                                             tick=entry["tick"]) from None
                else:
                    raise ReplayMismatch(f"refused input at {_where(entry)}: the replay accepted "
                                         f"{entry['request']}", frame=entry["frame"], tick=entry["tick"])
            elif kind in INPUT_TYPES:
                try:
                    ex.submit(request_of(entry))
                except ModeError as exc:
                    raise ReplayMismatch(f"{kind} at {_where(entry)}: the replay refused it: {exc}",
                                         frame=entry["frame"], tick=entry["tick"]) from None
            else:
                raise ReplayMismatch(f"journal entry of unknown type {kind!r} at {_where(entry)}",
                                     frame=entry.get("frame"), tick=entry.get("tick"))
        wall_s = time.perf_counter() - wall0
        if recorder is not None:
            rows = ex.telemetry()
            if len(rows):
                summary = summarize(scenario, rows, ex.end_reason, wall_s, model=scenario.model)
                summary["replay_of"] = str(Path(journal_path))
                summary["complete"] = complete
                summary["dumps_verified"] = verified[0]
                summary["final_state_sha256"] = ex.state_hash()[0]
                recorder.finish(ex, summary)
    except ReplayMismatch as exc:
        if changed_note:
            exc.args = (str(exc) + changed_note,)
        raise
    finally:
        if recorder is not None:
            recorder.close()
    if changed and problem is None:
        problem = f"asset files changed since the run: {', '.join(changed)}"
    if not complete and problem is None:
        problem = "journal has no end record (run cut short): replayed to its last entry"
    return ReplayResult(complete=complete, entries=len(entries), dumps_verified=verified[0],
                        rows=ex.rows_recorded, frame=ex.frame, tick=ex.tick, wall_s=wall_s, problem=problem,
                        executive=ex)
