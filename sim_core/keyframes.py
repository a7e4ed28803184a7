"""Keyframes: the whole machine state (digital, analog, DOS arrays) and the executive's own
(mode, time scale, DUMP schedule, counters, the once-per-frame bookkeeping of its inputs),
captured while flying so that a rewind can restore the nearest one at or before an instant and
fly forward from there (sim_core.branching).

A keyframe is taken at a frame boundary in OP, after the executive has serviced it (queued
inputs applied, the periodic DUMP typed). It records ``journal_index``, the number of journal
entries written before it: re-flying the journal's entries from that index on (as replay does)
reproduces the flight. The executive's input queue is not kept: every queued input is in the
journal where it took effect, and the re-flight submits it there.

Each keyframe is stamped with the sha256 of the asset files its scenario reads and with the
code's version (sim_core.recorder.software_version); ``restore`` refuses one whose stamp no
longer matches (a changed vehicle, control law, profile or atmosphere table, or other code,
would fly another flight from the same numbers).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sim_core.dos.modes import EndReason, Mode
from sim_core.dos.timing import TICKS_PER_S

DEFAULT_INTERVAL_S = 10.0  # simulated seconds between keyframes (benchmarks/bench_rewind.py)


class KeyframeError(ValueError):
    """A keyframe that cannot be restored here (its stamp does not match)."""


def code_stamp() -> dict:
    from sim_core.recorder import software_version

    sw = software_version()
    return {"version": sw["version"], "git_commit": sw["git_commit"]}


@dataclass(frozen=True)
class Keyframe:
    tick: int
    flight: int  # len(executive.flight_starts): which flight since the last IC / TIC
    frame: int  # telemetry rows recorded before it
    journal_index: int
    listing_lines: int
    arrays: dict = field(repr=False)  # name -> copy of the machine's array
    executive: dict = field(repr=False)  # the executive's scalars and small lists
    scenario: object = field(repr=False)
    assets: dict = field(repr=False)
    code: dict = field(repr=False)

    @property
    def t_s(self) -> float:
        return self.tick / TICKS_PER_S

    @property
    def nbytes(self) -> int:
        """The bytes this keyframe holds of its own (the frozen tables are shared, not copied)."""
        return sum(a.nbytes for a in self.arrays.values() if a.flags.writeable)


_SCALARS = ("time_scale", "held_s", "transfers", "da_presses", "dump_count", "_tp_ticks", "_next_dump_tick")


def capture(ex, assets: dict | None = None) -> Keyframe:
    """The executive's whole state now (call it at a serviced frame boundary)."""
    from sim_core.recorder import asset_files

    state = {name: getattr(ex, name) for name in _SCALARS}
    state.update(mode=int(ex.mode), end_reason=int(ex.end_reason), flight_starts=list(ex.flight_starts),
                 applied_at=dict(ex._applied_at))
    return Keyframe(tick=ex.tick, flight=len(ex.flight_starts), frame=ex.rows_recorded, journal_index=ex.journal_count,
                    listing_lines=len(ex.listing), arrays={k: v if not v.flags.writeable else v.copy()
                            for k, v in ex.machine.arrays().items()},
                    executive=state, scenario=ex.scenario,
                    assets=assets if assets is not None else asset_files(ex.scenario), code=code_stamp())


def check_stamp(kf: Keyframe):
    from sim_core.recorder import asset_files

    now = asset_files(kf.scenario)
    changed = sorted(k for k in set(now) | set(kf.assets) if now.get(k) != kf.assets.get(k))
    if changed:
        raise KeyframeError(f"keyframe at t = {kf.t_s:g} s refused: asset files changed since it was taken: "
                            f"{', '.join(changed)}")
    if code_stamp() != kf.code:
        raise KeyframeError(f"keyframe at t = {kf.t_s:g} s refused: taken by code {kf.code}, this is {code_stamp()}")


def restore(kf: Keyframe, telemetry: np.ndarray, listing: list, recorder=None, keep_journal: bool = True):
    """A new Executive standing exactly where ``kf`` was taken. ``telemetry`` and ``listing``
    are the flight's rows and print-out so far (at least kf.frame rows and kf.listing_lines
    lines: the flight's own, which the keyframe does not copy)."""
    from sim_core.executive import Executive

    check_stamp(kf)
    if len(telemetry) < kf.frame or len(listing) < kf.listing_lines:
        raise KeyframeError(f"keyframe at t = {kf.t_s:g} s: the flight's telemetry / print-out ends before it")
    ex = Executive(kf.scenario, recorder, keep_journal=keep_journal)
    m = ex.machine
    arrays = m.arrays()
    if set(arrays) != set(kf.arrays):
        raise KeyframeError(f"keyframe at t = {kf.t_s:g} s: its arrays are not this machine's")
    for name, a in arrays.items():
        if name == "counters":
            continue
        if a.flags.writeable:
            np.copyto(a, kf.arrays[name])
        elif not np.array_equal(a, kf.arrays[name], equal_nan=True):  # a shared table, frozen: never written
            raise KeyframeError(f"keyframe at t = {kf.t_s:g} s: the table {name} differs from this machine's")
    counters = kf.arrays["counters"]
    if m.kind == "hybrid":
        m.m.tick, m.m.started = int(counters[0]), int(counters[1])
    else:
        m.tick, m._frame_ticks, m.reported = (int(c) for c in counters)
    st = kf.executive
    for name in _SCALARS:
        setattr(ex, name, st[name])
    ex.mode = ex._pending_mode = Mode(st["mode"])
    ex.end_reason = EndReason(st["end_reason"])
    ex.flight_starts = list(st["flight_starts"])
    ex._applied_at = dict(st["applied_at"])
    ex.journal_count = kf.journal_index
    ex._chunks = [np.array(telemetry[:kf.frame], copy=True)] if kf.frame else []
    ex.rows_recorded = kf.frame
    ex.listing = list(listing[:kf.listing_lines])
    return ex


class KeyframeStore:
    """The keyframes of one line of flight, taken every ``interval_s`` of simulated time (and at
    the first serviced boundary of each flight). ``fork(flight, journal_index)`` the ones a
    branch shares with its parent."""

    def __init__(self, interval_s: float = DEFAULT_INTERVAL_S, frames: list | None = None):
        if not interval_s > 0:
            raise ValueError("keyframe interval must be positive")
        self.interval_ticks = round(interval_s * TICKS_PER_S)
        self.frames: list[Keyframe] = list(frames or [])
        self._assets = None  # (scenario, hashes): the asset files are hashed once per scenario

    def due_tick(self, ex) -> int:
        """The tick at or after which the next keyframe is due (the executive stops at the first
        frame boundary there, as for a periodic DUMP)."""
        last = self.frames[-1] if self.frames else None
        if last is None or last.flight != len(ex.flight_starts):
            return ex.tick
        return last.tick + self.interval_ticks

    def maybe_take(self, ex):
        flight = len(ex.flight_starts)
        last = self.frames[-1] if self.frames else None
        if last is not None and last.flight == flight and ex.tick < last.tick + self.interval_ticks:
            return None
        if self._assets is None or self._assets[0] is not ex.scenario:
            from sim_core.recorder import asset_files

            self._assets = (ex.scenario, asset_files(ex.scenario))
        kf = capture(ex, self._assets[1])
        self.frames.append(kf)
        return kf

    def before(self, flight: int, tick: int, journal_index: int | None = None) -> Keyframe | None:
        """The newest keyframe of ``flight`` at or before ``tick`` (and, given, not past the
        journal entry ``journal_index``)."""
        best = None
        for kf in self.frames:
            if kf.flight == flight and kf.tick <= tick and (journal_index is None or kf.journal_index <= journal_index):
                best = kf
        return best

    def fork(self, flight: int, tick: int, journal_index: int) -> "KeyframeStore":
        keep = [kf for kf in self.frames if kf.flight < flight or
                (kf.flight == flight and kf.tick <= tick and kf.journal_index <= journal_index)]
        out = KeyframeStore(1.0, keep)
        out.interval_ticks = self.interval_ticks
        return out

    @property
    def nbytes(self) -> int:
        return sum(kf.nbytes for kf in self.frames)

    def __len__(self):
        return len(self.frames)


__all__ = ["DEFAULT_INTERVAL_S", "Keyframe", "KeyframeError", "KeyframeStore", "capture", "check_stamp", "restore"]
