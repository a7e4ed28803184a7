"""Branches: a flight forked from an earlier instant of another (the instructor's rewind and
fly-out, a replay's "take control", ``run_sim.py branch``), kept beside it as a run folder of its
own.

``fork(source, t_s)`` restores the newest keyframe (sim_core.keyframes) of the source's present
flight at or before ``t_s`` (or starts from the beginning when there is none) and re-flies the
source's journal from there to the first frame boundary at or after ``t_s`` (every DUMP on the
way verified as in replay), then stands in HOLD there. The fork is journaled as a ``fork``
record with the parent's state hash at that instant.

A branch's journal is a journal like any other, complete from the start: the header names the
parent (``branch``: parent run, fork frame, tick, t_s, parent state hash, the number of the
parent's entries it shares), then the parent's entries up to the fork, verbatim, the fork record,
and the branch's own entries. So ``run_sim.py replay BRANCH/journal.jsonl`` re-flies it alone,
verifying every hash through the fork (sim_core.replay checks the fork record's hash too). The
parent's files are never written to.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sim_core.dos.modes import Mode
from sim_core.dos.timing import TICKS_PER_S
from sim_core.keyframes import KeyframeStore, restore
from sim_core.recorder import Recorder, read_journal
from sim_core.replay import FORK_INPUT_TYPES, JournalPlayer, ReplayMismatch, journal_scenario


class BranchError(ValueError):
    """A fork that cannot be made (bad instant, nothing flown, ...): nothing was changed."""


@dataclass
class ForkSource:
    """What a fork reads of its parent: the journal (header and entries), how far the present
    flight went (``end_tick``), and, from a live session, its telemetry, print-out and keyframes
    (without them the fork re-flies from the start of the journal)."""

    run: str | None
    header: dict
    entries: list
    end_tick: int
    ended: bool = False  # the flight reached END (its last instant is not a place to stand)
    telemetry: np.ndarray | None = None
    listing: list | None = None
    keyframes: KeyframeStore | None = None
    lineage: list = field(default_factory=list)  # the parent's own ancestors (run names), oldest first

    def flight_start_index(self) -> int:
        """The journal index where the present flight begins (after the last IC / TIC)."""
        start = 0
        for i, e in enumerate(self.entries):
            if e["type"] == "button" and e.get("button") in ("IC", "TIC"):
                start = i + 1
        return start

    def flown(self) -> bool:
        start = self.flight_start_index()
        return any(e["type"] == "button" and e.get("button") == "OP" for e in self.entries[start:]) or self.end_tick > 0


def source_from_run(run_dir) -> ForkSource:
    """A recorded run folder as a fork's parent (its journal alone)."""
    run_dir = Path(run_dir)
    journal = run_dir / "journal.jsonl" if run_dir.is_dir() else run_dir
    if not journal.is_file():
        raise BranchError(f"{run_dir}: no journal.jsonl (not a run folder)")
    header, entries, _ = read_journal(journal)
    start = 0
    for i, e in enumerate(entries):
        if e["type"] == "button" and e.get("button") in ("IC", "TIC"):
            start = i + 1
    flight = entries[start:]
    end_tick = max((e["tick"] for e in flight), default=0)
    ended = any(e["type"] == "end" for e in flight)
    lineage = list((header.get("branch") or {}).get("lineage", []))
    if header.get("branch"):
        lineage.append(header["branch"].get("parent"))
    return ForkSource(run=journal.parent.name, header=header, entries=entries, end_tick=end_tick, ended=ended,
                      lineage=lineage)


@dataclass
class Fork:
    executive: object
    source: ForkSource
    index: int  # the parent's entries the branch shares (its journal's prefix)
    record: dict  # the fork record, as journaled
    mark: int  # where the branch's own entries begin in executive.entries (the fork record)
    keyframe_t_s: float | None  # the keyframe restored (None: flown from the start)
    wall_s: float
    dumps_verified: int

    @property
    def info(self) -> dict:
        """The header's ``branch`` (and the status's): parent, fork instant and hash."""
        r = self.record
        return {"parent": self.source.run, "fork_t_s": r["t_s"], "fork_frame": r["frame"], "fork_tick": r["tick"],
                "parent_state_sha256": r["parent_state_sha256"], "parent_entries": self.index,
                "lineage": [*self.source.lineage, self.source.run]}


def check_instant(source: ForkSource, t_s) -> int:
    """The goal tick of a fork at ``t_s``, or BranchError naming what is wrong."""
    if isinstance(t_s, bool) or not isinstance(t_s, (int, float)) or not math.isfinite(t_s):
        raise BranchError(f"t_s: must be a finite number of seconds (got {t_s!r})")
    if not source.flown():
        raise BranchError("t_s: nothing flown yet in this flight: there is no earlier instant to return to")
    end_s = source.end_tick / TICKS_PER_S
    if not 0.0 <= t_s <= end_s:
        raise BranchError(f"t_s: {t_s:g} s is outside the flown span 0..{end_s:g} s of this flight")
    return math.ceil(t_s * TICKS_PER_S - 1e-6)


def _start_state(source: ForkSource, goal: int):
    """(executive, first entry to play, keyframe) for a fork at ``goal``: the newest usable
    keyframe of the present flight, or a fresh executive at the journal's start."""
    from sim_core.executive import Executive

    start = source.flight_start_index()
    kf = None
    if source.keyframes is not None and source.telemetry is not None and source.listing is not None:
        for cand in reversed(source.keyframes.frames):
            if cand.journal_index < start or cand.tick > goal or cand.journal_index > len(source.entries):
                continue
            # at the goal's own tick, only a keyframe taken before anything that does not belong to
            # the instant (JournalPlayer.at_instant) was applied there
            same = [e for e in source.entries[start:cand.journal_index] if e["tick"] == cand.tick]
            if cand.tick == goal and any(not (e["type"] in FORK_INPUT_TYPES or (e["type"] == "dump" and e.get("periodic")))
                                         for e in same):
                continue
            kf = cand
            break
    if kf is not None:
        return restore(kf, source.telemetry, source.listing), kf.journal_index, kf
    scenario = journal_scenario(source.header, source.run or "journal")
    return Executive(scenario), 0, None


def fork(source: ForkSource, t_s, progress=None) -> Fork:
    """Stand in HOLD at the first frame boundary at or after ``t_s`` of the source's present
    flight, exactly as the source was there (see the module docstring). BranchError for a bad
    instant; ReplayMismatch if the re-flight does not meet the journal's hashes."""
    goal = check_instant(source, t_s)
    wall0 = time.perf_counter()
    ex, first, kf = _start_state(source, goal)
    t0 = ex.tick

    def tell(done, total):
        if progress is not None:
            span = max(1, goal - t0)
            progress(min(1.0, max(0.0, (ex.tick - t0) / span)))

    player = JournalPlayer(ex, source.entries, start=first, complete_expected=source.ended, progress=tell)
    player.play(stop_tick=goal)
    if ex.mode == Mode.END:
        raise BranchError(f"t_s: the flight ended at {ex.t_s:g} s, before a frame boundary at or after {t_s:g} s: "
                          f"choose an earlier instant")
    if ex.journal_count != player.i:
        raise ReplayMismatch(f"fork at {ex.t_s:g} s: the re-flight journaled {ex.journal_count} entries where the "
                             f"parent has {player.i}")
    digest, each = ex.state_hash()
    mark = len(ex.entries)
    record = ex._journal({"type": "fork", "parent": source.run, "parent_entry": player.i,
                          "parent_state_sha256": digest, "parent_arrays": each})
    if ex.mode == Mode.OP:
        ex.press("HOLD")  # at the boundary: applied now, journaled as the branch's first input
    if source.keyframes is not None:
        ex.keyframes = source.keyframes.fork(len(ex.flight_starts), ex.tick, player.i)
    ex.on_dump = None
    if progress is not None:
        progress(1.0)
    return Fork(executive=ex, source=source, index=player.i, record=record, mark=mark,
                keyframe_t_s=None if kf is None else kf.t_s, wall_s=time.perf_counter() - wall0,
                dumps_verified=player.verified)


def start_recording(fk: Fork, out_dir, keep_journal: bool = False) -> Recorder:
    """The branch's run folder: its journal (header naming the parent, the parent's entries up to
    the fork, the fork record and what the branch did since), and the executive's recorder from
    now on. The parent's folder is only read."""
    src = fk.source
    scenario = journal_scenario(src.header, src.run or "journal")
    rec = Recorder(out_dir, scenario, branch=fk.info)
    for entry in src.entries[:fk.index]:
        rec.entry(entry)
    ex = fk.executive
    for entry in list(ex.entries)[fk.mark:]:
        rec.entry(entry)
    ex.recorder = rec
    if not keep_journal:  # as the live session: the journal is the file, not memory as well
        from collections import deque

        ex.entries = deque(ex.entries, maxlen=1)
        ex.dumps = deque(ex.dumps, maxlen=1)
    return rec


def branch_run(run_dir, at_s: float, out_dir, events_path=None, on_refused=None) -> dict:
    """``run_sim.py branch``: fork a recorded run at ``at_s``, fly on from there (the events
    file's [[events]] at their times, which must not be before the fork) to the end, and write the
    branch's run folder. Returns its summary."""
    from sim_core.events import play_events
    from sim_core.scenario import ScenarioError, parse_events, read_toml
    from sim_core.telemetry import summarize

    source = source_from_run(run_dir)
    events = []
    scenario = journal_scenario(source.header, source.run or "journal")
    if events_path is not None:
        path = Path(events_path)
        if not path.is_file():
            raise BranchError(f"--events: no file {str(path)!r}")
        doc = read_toml(path, "events file", BranchError)
        unknown = sorted(set(doc) - {"events"})
        if unknown:
            raise BranchError(f"--events: {path.name}: only [[events]] tables belong here (not {', '.join(unknown)})")
        try:
            events = list(parse_events(doc.get("events", []), scenario.tf_s, scenario.model))
        except ScenarioError as exc:
            raise BranchError(str(exc)) from None
        early = [e for e in events if e["t_s"] < at_s]
        if early:
            raise BranchError(f"--events: events[{early[0]['index']}] at t = {early[0]['t_s']:g} s is before the "
                              f"fork at {at_s:g} s")
    fk = fork(source, at_s)
    ex = fk.executive
    out_dir = Path(out_dir)
    rec = start_recording(fk, out_dir, keep_journal=True)
    wall0 = time.perf_counter()
    try:
        ex.press("OP")
        refused = play_events(ex, events, on_refused)
        ex.run_to_end()
        rows = ex.telemetry()
        summary = summarize(ex.scenario, rows, ex.end_reason, time.perf_counter() - wall0, model=ex.scenario.model)
        summary["branch"] = fk.info
        summary["events"] = {"given": len(events), "refused": refused}
        summary["dumps"] = ex.dump_count
        summary["final_state_sha256"] = ex.state_hash()[0]
        rec.finish(ex, summary)
    finally:
        rec.close()
    return summary


def branch_tree(runs: list[dict]) -> list[dict]:
    """The recordings list as a tree: each run with ``children`` (its branches), roots first.
    ``runs`` are sim_core-independent dicts with ``run`` and ``parent`` (None for a root)."""
    by = {r["run"]: {**r, "children": []} for r in runs}
    roots = []
    for r in by.values():
        parent = r.get("parent")
        if parent in by and parent != r["run"]:
            by[parent]["children"].append(r)
        else:
            roots.append(r)
    return roots


__all__ = ["BranchError", "Fork", "ForkSource", "branch_run", "branch_tree", "check_instant", "fork",
           "source_from_run", "start_recording"]
