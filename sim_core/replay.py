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


FORK_INPUT_TYPES = ("input", "control", "failure", "refused")  # applied at a fork's instant (see at_instant)


class JournalPlayer:
    """Plays a journal's entries on an executive, from ``start`` on, as replay does: every input
    at the frame and tick the journal says it took effect, every DUMP typed there and compared
    with the journal's (frame, tick, state hash), a branch's fork compared with the parent's
    state hash. ``play(stop)`` plays up to an instant (see ``at_instant``), ``play()`` to the
    end of the journal; ``progress(done, total)`` is called now and then (every entry)."""

    def __init__(self, ex, entries, start: int = 0, complete_expected: bool | None = None, progress=None):
        self.ex = ex
        self.entries = entries
        self.i = start
        self.expected_dumps = [e for e in entries if e["type"] == "dump"]
        self.next_dump = sum(1 for e in entries[:start] if e["type"] == "dump")
        self.verified = 0
        self.complete_expected = (any(e["type"] == "end" for e in entries) if complete_expected is None
                                  else complete_expected)
        self.complete = False
        self.progress = progress
        ex.on_dump = self._check_dump

    def _check_dump(self, record):
        ex = self.ex
        got = ex.entries[-1]  # the dump entry just journaled (frame, tick, values, hash)
        k = self.next_dump
        if k >= len(self.expected_dumps):
            if self.complete_expected:
                raise ReplayMismatch(f"DUMP at {_where(got)}: the journal has no DUMP here",
                                     frame=got["frame"], tick=got["tick"])
            return  # past the end of a cut-short journal
        exp = self.expected_dumps[k]
        if exp.get("periodic") != record["periodic"]:
            raise ReplayMismatch(f"DUMP at {_where(got)}: periodic = {record['periodic']} in the replay, "
                                 f"{exp.get('periodic')} in the journal", frame=got["frame"], tick=got["tick"])
        compare_state(exp, got, "DUMP")
        self.next_dump += 1
        self.verified += 1

    def at_instant(self, entry, stop_tick: int) -> bool:
        """Does ``entry`` belong to the state at the frame boundary ``stop_tick``? Everything
        before that tick does; at it, what the flight met on arriving there: the inputs applied
        at the boundary and its periodic DUMP (and, out of OP, everything up to the OP that
        resumed the flight), not a later button or the instructor's DUMP."""
        if entry["tick"] != stop_tick:
            return entry["tick"] < stop_tick
        if self.ex.mode != Mode.OP:
            return entry["type"] != "end"
        return entry["type"] in FORK_INPUT_TYPES or (entry["type"] == "dump" and entry.get("periodic"))

    def play(self, stop_tick: int | None = None):
        """Play entries (all, or those ``at_instant(stop_tick)``); with ``stop_tick``, then fly on
        to that boundary and apply what was queued there. Returns the executive."""
        ex, entries = self.ex, self.entries
        total = len(entries)
        while self.i < total:
            entry = entries[self.i]
            if stop_tick is not None and ex.mode == Mode.OP and entry["tick"] >= stop_tick:
                # the instant is the frame boundary the flight arrives at (the grid as it is by now)
                stop_tick = ex.boundary_at_or_after(stop_tick)
            if stop_tick is not None and not self.at_instant(entry, stop_tick):
                break
            if entry["type"] == "end":
                self._end(entry)
                self.i += 1
                break
            self.step(entry)
            self.i += 1
            if self.progress is not None:
                self.progress(self.i, total)
        if stop_tick is not None and ex.mode == Mode.OP:
            ex.advance_until(stop_tick, service_arrival=False)
            ex._flush_queue(once_per_input=True)
        return ex

    def _end(self, entry):
        ex = self.ex
        ex.run_to_end()
        if ex.mode != Mode.END:
            raise ReplayMismatch(f"end: the journal's run ended at {_where(entry)}; the replay is in "
                                 f"{ex.mode.name} at tick {ex.tick}", frame=entry["frame"], tick=entry["tick"])
        compare_state(entry, ex.entries[-1], "end of run")
        self.complete = True

    def step(self, entry):
        """One journal entry (not the end): fly to where it took effect, then apply it."""
        ex = self.ex
        kind = entry["type"]
        before = self.verified
        if ex.mode == Mode.OP:
            # arrive without servicing the boundary: its inputs and DUMP follow in the journal's order
            ex.advance_until(entry["tick"], service_arrival=False)
        if (ex.frame, ex.tick) != (entry["frame"], entry["tick"]):
            raise ReplayMismatch(f"{kind} entry at {_where(entry)}: the replay is at frame {ex.frame} tick "
                                 f"{ex.tick} ({ex.mode.name})", frame=entry["frame"], tick=entry["tick"])
        if kind == "dump":
            if entry.get("periodic"):
                ex.service_boundary()
                if self.verified == before:
                    raise ReplayMismatch(f"periodic DUMP at {_where(entry)}: the replay typed none",
                                         frame=entry["frame"], tick=entry["tick"])
            else:
                ex.press("DUMP")
        elif kind == "fork":  # a branch's journal: the parent's state where the branch left it
            ex._flush_queue(once_per_input=True)
            got = {"frame": ex.frame, "tick": ex.tick, "state_sha256": ex.state_hash()[0],
                   "arrays": ex.state_hash()[1]}
            exp = {**entry, "state_sha256": entry["parent_state_sha256"], "arrays": entry.get("parent_arrays", {})}
            compare_state(exp, got, f"fork from {entry.get('parent')}")
            ex._journal({k: v for k, v in entry.items() if k not in ("frame", "tick", "t_s", "mode", "wall_s")})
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
    recorder = Recorder(out_dir, scenario, branch=header.get("branch")) if out_dir is not None else None
    wall0 = time.perf_counter()
    ex = Executive(scenario, recorder)
    player = JournalPlayer(ex, entries)
    try:
        player.play()
        complete = player.complete
        wall_s = time.perf_counter() - wall0
        if recorder is not None:
            rows = ex.telemetry()
            if len(rows):
                summary = summarize(scenario, rows, ex.end_reason, wall_s, model=scenario.model)
                summary["replay_of"] = str(Path(journal_path))
                summary["complete"] = complete
                summary["dumps_verified"] = player.verified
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
    return ReplayResult(complete=complete, entries=len(entries), dumps_verified=player.verified,
                        rows=ex.rows_recorded, frame=ex.frame, tick=ex.tick, wall_s=wall_s, problem=problem,
                        executive=ex)
