"""The simulation behind the cockpit server: a live session (an Executive with its recorder) or
a replay (a second Executive re-flying a journal), driven by the pacing loop in the core thread.

Everything here runs in the core thread (cockpit.pacing.Pacer): the server reaches it only
through ``Core.run(fn)`` (a command executed between slices) and receives frames through the
latest-wins slot and events through ``on_event(kind, payload)`` (called in the core thread;
the server hands them to its event loop thread-safely).

Faults: a non-finite value in the machine's state (checked after every slice and every
command), an exception in ``advance``, or the kernel's own non-finite stop put the session in
HOLD (at the frame boundary; the executive's HOLD) with a DUMP, and send a ``fault`` event for
the instructor. The fault stands (OP refused) until IC, TIC or a new scenario.
"""

from __future__ import annotations

import json
import logging
import math
import re
from pathlib import Path

import numpy as np

from cockpit.pacing import LatestSlot, Pacer, timestamp, wall_clock
from cockpit.protocol import SLIDERS
from sim_core import printout
from sim_core import variables as C
from sim_core.analog import state as Y
from sim_core.events import apply_event, describe_event
from sim_core.dos.mode_control import ModeError
from sim_core.dos.modes import EndReason, Mode
from sim_core.dos.timing import TICKS_PER_S
from sim_core.branching import ForkSource, check_instant, fork, start_recording
from sim_core.executive import Executive
from sim_core.keyframes import KeyframeStore
from sim_core.recorder import Recorder, read_journal
from sim_core.scenario import SCENARIOS_DIR, ScenarioError, load_scenario, validate_initial
from sim_core.replay import journal_scenario

log = logging.getLogger("cockpit.session")
RUN_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")
RUN_FILES = ("journal.jsonl", "telemetry.csv", "telemetry.parquet", "dump.txt", "summary.json")
_CONTROL_NAMES = {code: name for name, code in Y.CONTROL_MODES.items()}


def scenario_names() -> list[str]:
    return sorted(p.stem for p in SCENARIOS_DIR.glob("*.toml"))


def load_named_scenario(name: str):
    """Only a scenario shipped in assets/scenarios/ (by its bare name): never a path."""
    if name not in scenario_names():
        raise ScenarioError(f"scenario {name!r}: not one of {', '.join(scenario_names())}")
    return load_scenario(SCENARIOS_DIR / f"{name}.toml")


def new_run_dir(runs_dir: Path, name: str) -> Path:
    runs_dir.mkdir(parents=True, exist_ok=True)
    base = f"live-{timestamp()}-{name}"
    path, k = runs_dir / base, 1
    while path.exists():
        k += 1
        path = runs_dir / f"{base}-{k}"
    return path


def list_runs(runs_dir: Path, limit: int = 200) -> list[dict]:
    """Run folders under runs_dir (one level) that hold a journal, newest first."""
    out = []
    if not runs_dir.is_dir():
        return out
    for d in runs_dir.iterdir():
        journal = d / "journal.jsonl"
        if not d.is_dir() or not RUN_ID.match(d.name) or not journal.is_file():
            continue
        info = {"run": d.name, "files": [f for f in RUN_FILES if (d / f).is_file()],
                "journal_bytes": journal.stat().st_size, "mtime": journal.stat().st_mtime}
        try:
            with open(journal, encoding="utf-8") as f:
                header = json.loads(f.readline() or "{}")
            info["scenario"] = header.get("scenario_name")
            info["created_utc"] = header.get("created_utc")
            branch = header.get("branch") or {}
            info["parent"] = branch.get("parent")  # a branch of another run (sim_core.branching)
            if branch:
                info["fork_t_s"] = branch.get("fork_t_s")
        except (OSError, ValueError):
            info["scenario"] = None
        out.append(info)
    out.sort(key=lambda r: r["mtime"], reverse=True)
    return out[:limit]


def resolve_run(runs_dir: Path, run: str) -> Path:
    """The run folder named ``run`` (a bare folder name listed by list_runs), or ValueError."""
    if not isinstance(run, str) or not RUN_ID.match(run) or ".." in run:
        raise ValueError(f"run {run!r}: not a run name")
    path = (runs_dir / run).resolve()
    if path.parent != runs_dir.resolve() or not (path / "journal.jsonl").is_file():
        raise ValueError(f"run {run!r}: no such recording")
    return path


# ------------------------------------------------------------------------------------ drivers


class _Driver:
    """What the live session and the replay share: the frame, the fault checks, the print-out."""

    kind = "?"

    def __init__(self, ex: Executive, on_event):
        self.ex = ex
        self.on_event = on_event
        self.generation = 0
        self.fault_message: str | None = None
        self._listing_seen = 0
        self._arrays_of = None
        self._arrays = None
        self._idle = None  # (key, frame)
        self._last_status_key = None
        self.test_raise = False

    # -- pacer interface --------------------------------------------------------------------
    @property
    def tick(self) -> int:
        return self.ex.tick

    @property
    def time_scale(self) -> int:
        return self.ex.time_scale

    @property
    def analog_ticks(self) -> int:
        return self.ex.scenario.analog_ticks

    def anchor_key(self):
        return (id(self), self.generation, int(self.ex.mode), self.time_scale)

    def running(self) -> bool:
        return self.ex.mode == Mode.OP and self.fault_message is None

    def next_target(self, slice_ticks: int) -> int:
        ex = self.ex
        return min(ex.tick + slice_ticks, ex.boundary_at_or_after(ex.tick + 1))

    service_arrival = True  # a replay arrives at an entry's boundary unserviced (ReplayDriver)

    def advance(self, target: int):
        if self.test_raise:
            self.test_raise = False
            raise RuntimeError("injected test exception")
        self.ex.advance(target, self.service_arrival)

    def idle(self):
        pass

    def arrays(self) -> dict:
        m = self.ex.machine
        if self._arrays_of is not m:  # the same arrays for the machine's life (IC builds a new one)
            self._arrays_of, self._arrays = m, m.arrays()
        return self._arrays

    def frame(self) -> dict:
        """The present state as a telemetry frame. In OP (hybrid): the digital channels of the
        last frame, held (the DOS's D-A words), with the analog channels as they are *now*;
        otherwise the executive's snapshot (IC outputs, frozen values, test pattern), cached."""
        ex = self.ex
        if ex.mode == Mode.OP and ex.machine.kind == "hybrid" and ex.frame > 0:
            from sim_core.machine_kernel import fill_analog_channels

            a = self.arrays()
            row = a["scratch"].copy()
            fill_analog_channels(row, a["y"], a["out"])
        else:
            key = (id(ex.machine), ex.tick, int(ex.mode), ex.frame, ex.da_presses, self.generation, ex.transfers,
                   self._listing_seen, self.fault_message)
            if self._idle is None or self._idle[0] != key:
                self._idle = (key, ex.snapshot().copy())
            row = self._idle[1].copy()
        row[C.CH_T_S] = ex.t_s
        row[C.CH_MODE] = float(ex.mode)
        return {"row": row, "t_s": ex.t_s, "mode": ex.mode.name, "source": self.kind}

    def after_slice(self):
        self.check_fault()
        ex = self.ex
        if len(ex.listing) > self._listing_seen:
            lines = ex.listing[self._listing_seen:]
            self._listing_seen = len(ex.listing)
            self.on_event("printout", {"lines": list(lines), "source": self.kind})
        key = (int(ex.mode), ex.time_scale, self.fault_message, self.generation)
        if key != self._last_status_key:
            self._last_status_key = key
            self.on_event("changed", {})

    # -- faults -----------------------------------------------------------------------------
    def nonfinite(self) -> str | None:
        a = self.arrays()
        for name in ("y", "setup.state", "setup.inputs", "w"):
            arr = a.get(name)
            if arr is not None and not np.isfinite(arr).all():
                bad = int(np.flatnonzero(~np.isfinite(arr))[0])
                return f"non-finite value in the machine state ({name}[{bad}] = {arr[bad]!r}) at t = {self.ex.t_s:.3f} s"
        if self.ex.end_reason == EndReason.NONFINITE:
            return f"the state left the real numbers (kernel stop) at t = {self.ex.t_s:.3f} s"
        return None

    def check_fault(self):
        if self.fault_message is None:
            problem = self.nonfinite()
            if problem:
                self.fault(problem)

    def fault(self, message: str):
        """HOLD (at the frame boundary) and DUMP, and tell the instructor. Never raises."""
        if self.fault_message is not None:
            return
        self.fault_message = message
        ex = self.ex
        notes = []
        try:
            if ex.mode == Mode.OP:
                ex.press("HOLD")
                if ex.mode == Mode.OP:  # queued for the frame boundary: fly to it (nothing else)
                    ex.advance(ex.boundary_at_or_after(ex.tick))
        except Exception as exc:
            notes.append(f"HOLD failed: {exc!r}")
        try:
            if ex.mode in (Mode.IC, Mode.HOLD):
                ex.press("DUMP")
            else:  # END (the kernel's non-finite stop): type the DUMP of the last values ourselves
                lines = printout.dump_listing(ex.snapshot(), ex.frame, ex.tick, "HOLD", False)
                ex.listing.extend(lines)
        except Exception as exc:
            notes.append(f"DUMP failed: {exc!r}")
        self.on_event("fault", {"reason": message, "mode": ex.mode.name, "notes": notes, "source": self.kind})
        try:  # the print-out and status events of the HOLD and DUMP just made
            self.after_slice()
        except Exception:
            log.exception("after the fault %r: the print-out / status update failed", message)

    # -- read-outs --------------------------------------------------------------------------
    def status(self) -> dict:
        ex = self.ex
        st = ex.status()
        inp = ex.machine.inp
        st.update({"source": self.kind, "scenario": ex.scenario.name, "fault": self.fault_message,
                   "model": ex.machine.kind, "legal_buttons": list(ex.legal_buttons())})
        if ex.machine.kind == "hybrid":
            st["control"] = _CONTROL_NAMES.get(int(inp[Y.I_CONTROL_MODE]), "?")
            st["sliders"] = {"tdot_cmd": float(inp[Y.I_TDOT_CMD_R_S]),
                             "bank_trim": math.degrees(float(inp[Y.I_BANK_TRIM]))}
        return st


class LiveDriver(_Driver):
    kind = "live"

    def __init__(self, scenario, runs_dir: Path | None, on_event):
        self.scenario = scenario
        self.run_dir = new_run_dir(runs_dir, scenario.name) if runs_dir is not None else None
        self.recorder = Recorder(self.run_dir, scenario) if self.run_dir is not None else None
        # the journal goes to the recorder's file as it happens, not into memory as well (a
        # session flown for hours by a busy pilot would otherwise grow with every input)
        super().__init__(Executive(scenario, self.recorder, keep_journal=self.recorder is None), on_event)
        self.ex.keyframes = KeyframeStore()  # for the instructor's rewind (sim_core.keyframes)
        self.runs_dir = runs_dir
        self.desired_scale = self.ex.time_scale
        self.closed = False
        self.branch: dict | None = None  # this session as a branch of another run: parent, fork instant
        self.pending_fork = None  # a rewind's sim_core.branching.Fork, standing in HOLD until OP flies it out
        self._reset_events()

    # -- the scenario's [[events]], played live -------------------------------------------------
    # As in a batch run, each at the first frame boundary at or after its t_s (slices never
    # straddle a boundary, so the session stops on it), but only while the session flies: out
    # of OP (the instructor's HOLD, a scripted one) the due events wait. A scripted hold_s HOLD
    # resumes OP after hold_s seconds of wall time. IC, TIC and a new scenario start the script
    # again. Each event, applied or refused, is typed on the teletype.
    def _reset_events(self):
        self._event_next = 0
        self._resume_wall = None

    def _type_event(self, ev, what):
        line = f"EVENT {ev['index']} AT T = {ev['t_s']:.1f} SEC: {what}".upper()[:72]
        self.ex.listing.append(line)

    def _play_events(self):
        ex = self.ex
        if self._resume_wall is not None:
            if ex.mode != Mode.HOLD:  # the instructor resumed (or reset) first
                self._resume_wall = None
            elif wall_clock() >= self._resume_wall:
                self._resume_wall = None
                try:
                    ex.press("OP")
                except ModeError as exc:
                    self._type_event(self._held_by, f"OP after the hold refused: {'; '.join(exc.messages)}")
        events = ex.scenario.events
        while self._event_next < len(events) and ex.mode == Mode.OP and ex.at_boundary():
            ev = events[self._event_next]
            if ex.tick < math.ceil(ev["t_s"] * TICKS_PER_S - 1e-6):
                return
            self._event_next += 1
            try:
                if ev["kind"] == "button" and "hold_s" in ev:
                    ex.press("HOLD", hold_s=ev["hold_s"])
                    self._resume_wall, self._held_by = wall_clock() + ev["hold_s"], ev
                else:
                    apply_event(ex, ev)
                self._type_event(ev, describe_event(ev))
            except ModeError as exc:
                self._type_event(ev, f"{describe_event(ev)} refused: {'; '.join(exc.messages)}")

    def idle(self):
        self._play_events()

    def after_slice(self):
        self._play_events()
        super().after_slice()

    # commands (core thread)
    def press(self, name: str):
        ex = self.ex
        if name == "TIC":
            raise ModeError("TIC needs the new initial conditions: send {\"type\": \"tic\", \"values\": {...}}")
        if name == "OP" and self.fault_message:
            raise ModeError(f"OP refused: core fault ({self.fault_message}): press IC to start again")
        if name == "OP" and self.pending_fork is not None and "OP" in ex.legal_buttons():
            self._fly_out()
        ex.press(name)
        if name == "IC":
            if ex.mode == Mode.OP:
                # queued for the frame boundary: fly there now, so the IC (which rebuilds the
                # machine and resets the executive's pending mode) is not left behind later
                # presses in the executive's queue (they would be checked against a stale mode)
                ex.advance(ex.boundary_at_or_after(ex.tick))
            self._rebuilt()
        elif name == "TS":
            self.desired_scale = 1 if self.desired_scale == 20 else 20
        self.after_slice()
        return {"queued": ex.status()["queued"] > 0, "mode": ex.mode.name}

    def tic(self, values: dict):
        validate_initial(values, self.ex.scenario.earth, section="tic")  # ScenarioError per field
        self.ex.press("TIC", values=values)
        self._rebuilt()
        self.after_slice()
        return {"mode": self.ex.mode.name}

    def _rebuilt(self):
        self._reset_events()
        self.generation += 1
        self.fault_message = None
        self.desired_scale = self.ex.time_scale

    def set_time_scale(self, value: int):
        if value == self.desired_scale:
            return {"unchanged": True, "time_scale": value}
        out = self.press("TS")
        out["time_scale"] = value
        return out

    def status(self) -> dict:
        st = super().status()
        st["branch"] = None if self.branch is None else dict(self.branch)
        return st

    def slider(self, name: str, value: float):
        self.ex.set_input(SLIDERS[name]["input"], float(value))
        return {"queued": self.ex.status()["queued"] > 0}

    def control(self, mode: str):
        self.ex.set_control(mode)
        return {"queued": self.ex.status()["queued"] > 0}

    def failure(self, name: str, jet, clear: bool):
        self.ex.set_failure(name, jet=jet, clear=clear)
        return {"queued": self.ex.status()["queued"] > 0}

    # -- rewind and fly out (sim_core.branching) ---------------------------------------------
    def fork_source(self) -> ForkSource:
        """What a rewind re-flies: after a rewind not yet flown out, the same parent again; else
        this session's own recording (its journal file, telemetry, print-out and keyframes)."""
        if self.pending_fork is not None:
            return self.pending_fork.source
        if self.recorder is None:
            raise ModeError("rewind refused: this session is not recorded (no runs folder): there is no journal to re-fly")
        header, entries, _ = read_journal(self.recorder.journal_path)
        ex = self.ex
        lineage = list(self.branch["lineage"]) if self.branch else []
        return ForkSource(run=self.run_dir.name, header=header, entries=entries, end_tick=ex.tick,
                          ended=ex.mode == Mode.END, telemetry=ex.telemetry(), listing=ex.listing,
                          keyframes=ex.keyframes, lineage=lineage)

    def fork_from(self, source: ForkSource, t_s, progress=None, pacing: dict | None = None) -> dict:
        """Stand in HOLD at ``t_s`` of ``source`` (a rewind, or a replay's take control). The fork
        is made first: refused (BranchError) or failed, nothing has changed. Then this session's
        own recording, if still open, is closed (its files written; never touched again)."""
        fk = fork(source, t_s, progress)
        if self.pending_fork is None:
            self.close(pacing)
        self.pending_fork = fk
        self.ex = fk.executive
        self.recorder = None
        self.run_dir = new_run_dir(self.runs_dir, self.scenario.name) if self.runs_dir is not None else None
        self.closed = False
        self.branch = {"id": self.run_dir.name if self.run_dir is not None else None, **fk.info, "recording": False}
        events = self.ex.scenario.events
        self._reset_events()
        while self._event_next < len(events) and math.ceil(events[self._event_next]["t_s"] * TICKS_PER_S - 1e-6) <= fk.record["tick"]:
            self._event_next += 1  # played before the fork: in the journal's prefix already
        self.generation += 1
        self.fault_message = None
        self.desired_scale = self.ex.time_scale
        self._listing_seen = len(self.ex.listing)  # the re-flown print-out was typed before: not again
        self.after_slice()
        return {"t_s": self.ex.t_s, "tick": self.ex.tick, "frame": self.ex.frame, "mode": self.ex.mode.name,
                "branch": self.branch, "keyframe_t_s": fk.keyframe_t_s, "dumps_verified": fk.dumps_verified,
                "wall_s": round(fk.wall_s, 4)}

    def _fly_out(self):
        """OP after a rewind: the branch's run folder begins (journal complete from the start)."""
        fk, self.pending_fork = self.pending_fork, None
        if self.run_dir is not None:
            self.recorder = start_recording(fk, self.run_dir)
            self.branch["recording"] = True

    def hold_now(self):
        """HOLD at the next frame boundary (replay start, shutdown)."""
        ex = self.ex
        if ex.mode == Mode.OP:
            ex.press("HOLD")
            if ex.mode == Mode.OP:
                ex.advance(ex.boundary_at_or_after(ex.tick))
        self.after_slice()

    def close(self, pacing: dict | None = None):
        """End of the session: HOLD and DUMP (so the journal ends on a state hash), then the run
        folder's files."""
        if self.closed:
            return
        self.closed = True
        ex = self.ex
        try:
            if self.fault_message is None:
                self.hold_now()
                if ex.frame > 0 and ex.mode in (Mode.HOLD, Mode.IC):
                    ex.press("DUMP")
        except Exception:  # the run files are still written below; the journal then ends unhashed
            log.exception("closing the session: HOLD / DUMP failed")
        if self.recorder is not None:
            try:
                rows = ex.telemetry()
                if len(rows):
                    from sim_core.telemetry import summarize

                    summary = summarize(ex.scenario, rows, ex.end_reason, 0.0, model=ex.scenario.model)
                    summary.update({"live": True, "pacing": pacing, "fault": self.fault_message,
                                    "final_state_sha256": ex.state_hash()[0], "dumps": ex.dump_count})
                    self.recorder.finish(ex, summary)
            finally:
                self.recorder.close()


class ReplayDriver(_Driver):
    """Re-flies a journal paced at ``time_scale`` (the same steps as sim_core.replay.replay, a
    slice at a time), checking every DUMP's state hash against the journal."""

    kind = "replay"
    # arrive at the next entry's boundary without servicing it: its inputs and its DUMP follow in
    # the journal's order (sim_core.replay.JournalPlayer)
    service_arrival = False

    def __init__(self, journal_path: Path, time_scale: int, on_event, run_name: str = ""):
        header, entries, problem = read_journal(journal_path)
        scenario = journal_scenario(header, journal_path)
        super().__init__(Executive(scenario), on_event)
        self.ex.keyframes = KeyframeStore()  # for a take control from the replay (takeover_replay)
        self.header = header
        self.run = run_name
        self.entries = entries
        self.i = 0
        self.pace = int(time_scale)
        self.problem = problem
        self.finished = False
        self.expected_dumps = [e for e in entries if e["type"] == "dump"]
        self.verified = 0
        self.dump_entries = 0
        self._wait_until = None
        self._last_wall = None
        self.paused = False
        self.seeks = 0
        self._seeking = False
        self.ex.on_dump = self._check_dump
        self.journal_path = journal_path

    @property
    def time_scale(self) -> int:
        return self.pace

    def _check_dump(self, record):
        from sim_core.replay import ReplayMismatch, compare_state

        got = self.ex.entries[-1]
        k = self.verified
        if k >= len(self.expected_dumps):
            return
        exp = self.expected_dumps[k]
        if exp.get("periodic") != record["periodic"]:
            raise ReplayMismatch(f"DUMP at frame {got['frame']}: periodic differs from the journal")
        compare_state(exp, got, "DUMP")
        self.verified += 1

    def _limit(self):
        if self.i >= len(self.entries):
            return None
        e = self.entries[self.i]
        if e["type"] == "end":
            return self.ex.machine.final_tick
        return self.ex.boundary_at_or_after(e["tick"])

    def anchor_key(self):
        # a pause or a seek re-anchors the clock: the replay resumes from where it is, never
        # fast-forwarding over the paused time
        return super().anchor_key() + (self.paused, self.seeks)

    def running(self) -> bool:
        if self.paused or self.finished or self.fault_message or self.ex.mode != Mode.OP:
            return False
        limit = self._limit()
        return limit is None or self.ex.tick < limit or self.entries[self.i]["type"] == "end"

    def next_target(self, slice_ticks: int) -> int:
        target = super().next_target(slice_ticks)
        limit = self._limit()
        return target if limit is None else max(self.ex.tick + 1, min(target, limit))

    def idle(self):
        if not self.paused:
            self._apply_due()

    def set_paused(self, paused: bool):
        self.paused = bool(paused)
        return {"paused": self.paused, "t_s": self.ex.t_s}

    def seek(self, t_s: float):
        """Fly the journal ahead, as fast as the machine goes, to the first frame boundary at or
        after ``t_s`` (or the end); its inputs are applied and its DUMPs verified on the way, and
        the time it spent out of OP is not waited for. Backwards is not possible here: the
        caller replays from the start (a new driver) and seeks that."""
        if t_s < self.ex.t_s:
            raise ValueError(f"seek to {t_s:g} s: the replay is at {self.ex.t_s:g} s already")
        goal = math.ceil(t_s * TICKS_PER_S - 1e-6)
        self._seeking = True
        try:
            while not self.finished and self.fault_message is None:
                self._apply_due()
                if self.finished or self.ex.mode == Mode.END:
                    break
                if self.ex.mode == Mode.OP:
                    if self.ex.tick >= self.ex.boundary_at_or_after(goal):
                        break
                    target = self.next_target(self.ex.boundary_at_or_after(goal) - self.ex.tick)
                    self.ex.advance(target, self.service_arrival)
                elif self.i >= len(self.entries):
                    break  # out of OP with nothing left to apply: the replay is over
        except Exception as exc:
            self._stop(f"replay stopped: {exc}")
        finally:
            self._seeking = False
        self.seeks += 1
        self.after_slice()
        return {"t_s": self.ex.t_s, "mode": self.ex.mode.name, "finished": self.finished}

    def after_slice(self):
        if self.paused:
            return super().after_slice()
        try:
            self._apply_due()
        except Exception as exc:
            self._stop(f"replay stopped: {exc}")
        super().after_slice()

    def _stop(self, message):
        self.finished = True
        self.problem = message
        self.on_event("replay", {"finished": True, "problem": message, "run": self.run,
                                 "dumps_verified": self.verified})

    def _apply_due(self):
        from sim_core.replay import ReplayMismatch, compare_state, request_of

        ex = self.ex
        while not self.finished and self.fault_message is None:
            if self.i >= len(self.entries):
                if ex.mode == Mode.OP:
                    return  # a cut-short journal: fly on like the original would have
                self._stop(self.problem or "replay complete (the journal has no end record)")
                return
            e = self.entries[self.i]
            kind = e["type"]
            if kind == "end":
                if ex.mode == Mode.OP:
                    return
                compare_state(e, ex.entries[-1], "end of run")
                self.i += 1
                self.finished = True
                self.on_event("replay", {"finished": True, "problem": None, "run": self.run,
                                         "dumps_verified": self.verified, "complete": True})
                return
            if ex.mode == Mode.OP:
                if ex.tick < ex.boundary_at_or_after(e["tick"]):
                    return  # the pacer flies there first
            elif not self._seeking:  # time stands still: give each input a moment on the pages (at most 1 s)
                now = wall_clock()
                if self._wait_until is None:
                    gap = 0.0 if self._last_wall is None else max(0.0, e.get("wall_s", 0.0) - self._last_wall)
                    self._wait_until = now + min(gap, 1.0)
                if now < self._wait_until:
                    return
            self._wait_until = None
            self._last_wall = e.get("wall_s", self._last_wall)
            if (ex.frame, ex.tick) != (e["frame"], e["tick"]):
                raise ReplayMismatch(f"{kind} entry at frame {e['frame']} tick {e['tick']}: the replay is at "
                                     f"frame {ex.frame} tick {ex.tick}")
            if kind == "dump":
                self.dump_entries += 1
                if e.get("periodic"):
                    ex.service_boundary()
                else:
                    ex.press("DUMP")
                if self.verified < self.dump_entries:
                    raise ReplayMismatch(f"DUMP at frame {e['frame']}: the replay typed none")
            elif kind == "refused":
                try:
                    ex.submit(request_of(e))
                except ModeError:  # refused again, as the journal says it was
                    pass
                else:
                    raise ReplayMismatch(f"refused input at frame {e['frame']}: the replay accepted it")
            elif kind in ("button", "input", "control", "failure"):
                ex.submit(request_of(e))
                if kind == "button" and e.get("button") in ("IC", "TIC"):
                    self.generation += 1
            self.i += 1

    def fault(self, message: str):
        super().fault(message)
        if not self.finished:
            self._stop(f"replay stopped: {message}")

    def status(self) -> dict:
        st = super().status()
        st["replay"] = {"run": self.run, "time_scale": self.pace, "entry": self.i, "entries": len(self.entries),
                        "dumps_verified": self.verified, "finished": self.finished, "problem": self.problem,
                        "paused": self.paused, "seeks": self.seeks}
        st["legal_buttons"] = []
        return st


# --------------------------------------------------------------------------------------- core


def warm_up(scenario):
    """Load the compiled kernels (numba's cache) before the clock starts, so the first slice in
    OP is not late by the loading time: a throwaway executive flies a few slices."""
    d = _Driver(Executive(scenario), lambda kind, payload: None)
    d.frame()
    d.ex.press("OP")
    for _ in range(3):
        d.advance(d.next_target(64))
        d.frame()
        d.after_slice()
    d.ex.state_hash()
    d.status()


class Core:
    """The live session (or a replay) and the pacing thread that drives it."""

    def __init__(self, scenario_name: str = "nominal", runs_dir: Path | None = Path("runs"),
                 slice_ms: float = 12.5, on_event=None, scenario=None):
        self.runs_dir = Path(runs_dir) if runs_dir is not None else None
        self.slot = LatestSlot()
        self._on_event = on_event or (lambda kind, payload: None)
        sc = scenario if scenario is not None else load_named_scenario(scenario_name)
        warm_up(sc)
        self.live = LiveDriver(sc, self.runs_dir, self._event)
        self.pacer = Pacer(self.live, self.slot, slice_ms=slice_ms, on_error=self._loop_error)
        self.errors: list[str] = []
        self.rewinding: dict | None = None  # {t_s, progress} while a rewind re-flies

    def _event(self, kind, payload):
        try:
            self._on_event(kind, payload)
        except Exception:  # the server's side failed (its loop closing): the core flies on
            log.exception("core event %r not delivered", kind)

    def _loop_error(self, exc, tb):
        self.errors.append(tb)
        del self.errors[:-20]

    @property
    def driver(self) -> _Driver:
        return self.pacer.driver

    def start(self):
        self.pacer.start()

    def stop(self, timeout: float = 5.0) -> bool:
        """Stop the pacing thread, then close the live session (HOLD, DUMP, the run files).

        Only the core thread may touch the executive: if it does not end within ``timeout``
        (a long seek or flight in progress) the session is *not* closed from here, the failure
        is reported (logged, and False returned), and the core thread closes the session itself
        when it gets out of its step (Pacer's ``on_exit``)."""
        self.pacer.on_exit = self._close_live
        if not self.pacer.stop(timeout):
            log.error("the core thread did not stop within %.1f s: it will close the session itself "
                      "when its present step ends", timeout)
            return False
        self._close_live()
        return True

    def _close_live(self):
        self.live.close(self.pacer.stats.as_dict())  # idempotent: a second call does nothing

    def call(self, fn):
        """Run fn() in the core thread: a concurrent.futures.Future."""
        return self.pacer.call(fn)

    # -- commands (these run in the core thread) --------------------------------------------
    def _live(self) -> LiveDriver:
        if self.driver is not self.live:
            raise ModeError("a replay is running: stop it first (replay with stop: true)")
        return self.live

    def cmd_button(self, name):
        return self._live().press(name)

    def cmd_tic(self, values):
        return self._live().tic(values)

    def cmd_time_scale(self, value):
        return self._live().set_time_scale(value)

    def cmd_slider(self, name, value):
        return self._live().slider(name, value)

    def cmd_control(self, mode):
        return self._live().control(mode)

    def cmd_inputs(self, items):
        """The pilot's inputs as the server coalesced them, ``[(kind, name, value)]`` with kind
        ``slider`` or ``control``: one ``(True, result)`` or ``(False, exception)`` each."""
        out = []
        for kind, name, value in items:
            try:
                out.append((True, self.cmd_slider(name, value) if kind == "slider" else self.cmd_control(value)))
            except (ModeError, ValueError, KeyError) as exc:
                out.append((False, exc))
        return out

    def cmd_failure(self, name, jet, clear):
        return self._live().failure(name, jet, clear)

    def cmd_scenario(self, name):
        sc = load_named_scenario(name)  # refuse before closing anything
        if self.driver is not self.live:
            self.pacer.driver = self.live
        self.live.close(self.pacer.stats.as_dict())
        self.live = LiveDriver(sc, self.runs_dir, self._event)
        self.pacer.driver = self.live
        self._event("session", {"scenario": sc.name})
        return {"scenario": sc.name, "mode": self.live.ex.mode.name}

    def cmd_replay(self, run, time_scale):
        if self.runs_dir is None:
            raise ValueError("no runs folder: recording is off")
        path = resolve_run(self.runs_dir, run)
        replay = ReplayDriver(path / "journal.jsonl", time_scale, self._event, run_name=run)
        self.live.hold_now()
        self.pacer.driver = replay
        self._event("session", {"replay": run})
        return {"run": run, "time_scale": time_scale, "entries": len(replay.entries)}

    def _replay(self) -> "ReplayDriver":
        if self.driver is self.live:
            raise ValueError("no replay is running")
        return self.driver

    def cmd_replay_pause(self, paused: bool):
        return self._replay().set_paused(paused)

    def cmd_replay_seek(self, t_s: float):
        replay = self._replay()
        if t_s < replay.ex.t_s:  # backwards: from the start again
            replay = ReplayDriver(replay.journal_path, replay.pace, self._event, run_name=replay.run)
            self.pacer.driver = replay
        out = replay.seek(t_s)
        self._event("changed", {})
        return out

    def cmd_replay_stop(self):
        self._replay()  # refuses when none is running
        self.pacer.driver = self.live
        self._event("session", {"replay": None})
        return {"mode": self.live.ex.mode.name}

    def cmd_rewind(self, t_s):
        """The instructor's rewind: the live session stands in HOLD at ``t_s`` of its present
        flight (sim_core.branching.fork); progress goes out as ``rewinding`` events."""
        if self.driver is not self.live:
            raise ModeError("refused in a replay: a rewind re-flies the live session; take control of the replay "
                            "(takeover_replay) to fly a branch of the recording, or stop it first")
        live = self.live
        source = live.fork_source()
        return self._fork(live, source, t_s)

    def cmd_takeover_replay(self):
        """Take control at the running replay's present instant: a live branch of that recording,
        standing in HOLD there (OP flies it out)."""
        replay = self._replay()
        ex = replay.ex
        if replay.ex.frame == 0:
            raise ValueError("takeover_replay: the replay has not flown yet: nothing to take control of")
        # the replay has applied its journal up to entry i: the fork re-flies to the same instant
        source = ForkSource(run=replay.run, header=replay.header, entries=replay.entries[:replay.i],
                            end_tick=ex.tick, ended=ex.mode == Mode.END, telemetry=ex.telemetry(),
                            listing=ex.listing, keyframes=ex.keyframes,
                            lineage=list((replay.header.get("branch") or {}).get("lineage", [])))
        # a replay at its end: take control a frame before it (the end itself is no place to stand)
        t_s = max(0.0, ex.t_s - ex.dlt_s) if ex.mode == Mode.END else ex.t_s
        out = self._fork(self.live, source, t_s)
        self.pacer.driver = self.live
        self._event("session", {"replay": None})
        return out

    def _fork(self, live, source, t_s):
        last = [0.0]

        def progress(p):
            now = wall_clock()
            if p >= 1.0 or now - last[0] >= 0.1:
                last[0] = now
                self.rewinding = {"t_s": float(t_s), "progress": round(float(p), 3)}
                self._event("rewinding", dict(self.rewinding))

        check_instant(source, t_s)  # a bad instant is refused before anyone is told of a rewind
        self.rewinding = {"t_s": float(t_s), "progress": 0.0}
        self._event("rewinding", dict(self.rewinding))
        try:
            return live.fork_from(source, t_s, progress, self.pacer.stats.as_dict())
        finally:
            self.rewinding = None
            self._event("rewinding", None)

    def cmd_status(self):
        st = self.driver.status()
        st["rewinding"] = self.rewinding
        st["pacing"] = self.pacer.stats.as_dict()
        st["pacing"]["priority"] = self.pacer.priority_note
        if self.driver is not self.live:
            st["live"] = {"mode": self.live.ex.mode.name, "t_s": self.live.ex.t_s}
        rec = self.live.recorder
        st["recording"] = None if rec is None else {"run": self.live.run_dir.name, "journal_lines": rec.lines}
        return st

    def cmd_debug(self, action):
        d = self.driver
        if action == "state_hash":
            return {"state_sha256": d.ex.state_hash()[0], "tick": d.ex.tick, "mode": d.ex.mode.name}
        if action == "inject_nan":
            a = d.arrays()
            target = a["y"] if "y" in a else a["setup.state"]
            target[0] = math.nan
            return {"injected": "nan"}
        if action == "inject_exception":
            d.test_raise = True
            return {"injected": "exception"}
        if action == "stats":
            return self.pacer.stats.as_dict()
        raise ValueError(f"debug {action!r}")

    def session_info(self) -> dict:
        ex = self.driver.ex
        ic = ex.scenario.initial
        return {"scenario": ex.scenario.name, "model": ex.machine.kind, "source": self.driver.kind,
                "initial": {k: getattr(ic, k) for k in ic.__dataclass_fields__ if getattr(ic, k) is not None},
                "time_scale": ex.time_scale, "dlt_s": ex.dlt_s, "tf_s": ex.scenario.tf_s,
                "target": {"latitude_deg": ex.scenario.target_lat_deg, "longitude_deg": ex.scenario.target_lon_deg},
                "ticks_per_s": TICKS_PER_S}


__all__ = ["Core", "LiveDriver", "ReplayDriver", "list_runs", "load_named_scenario", "resolve_run", "scenario_names"]
