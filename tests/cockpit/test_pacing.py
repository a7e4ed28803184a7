"""The pacing loop against a stand-in driver (no server): absolute deadlines (no drift),
re-anchoring on HOLD and TS (a resume never fast-forwards), overruns reported, never hidden,
and simulated time never skipped. Wall time is measured against the pacer's own clock."""

import threading
import time

import pytest

from cockpit.pacing import LatestSlot, Pacer, slice_ticks, wall_clock
from sim_core.dos.timing import TICKS_PER_S


class FakeDriver:
    def __init__(self, scale=1):
        self.tick = 0
        self.time_scale = scale
        self.analog_ticks = 50  # 1/1280 s
        self.mode = "OP"
        self.gen = 0
        self.stall_once_s = 0.0
        self.flown = 0  # ticks integrated, to show none are skipped
        self.pending_scale = None

    def running(self):
        return self.mode == "OP"

    def anchor_key(self):
        return (self.mode, self.time_scale, self.gen)

    def frame_ticks(self):
        return TICKS_PER_S // 10 if self.time_scale == 1 else TICKS_PER_S

    def next_target(self, n):
        ft = self.frame_ticks()
        boundary = (self.tick // ft + 1) * ft
        return min(self.tick + n, boundary)

    def advance(self, target):
        if self.stall_once_s:
            time.sleep(self.stall_once_s)
            self.stall_once_s = 0.0
        self.flown += target - self.tick
        self.tick = target
        if self.pending_scale and self.tick % self.frame_ticks() == 0:  # TS at a frame boundary
            self.time_scale, self.pending_scale = self.pending_scale, None

    def frame(self):
        return {"t_s": self.tick / TICKS_PER_S, "tick": self.tick, "mode": self.mode, "row": None}

    def after_slice(self):
        pass

    def idle(self):
        pass

    def fault(self, message):
        raise AssertionError(message)


class Recorder:
    def __init__(self, slot):
        self.slot = slot
        self.samples = []
        self.lock = threading.Lock()
        slot.subscribe(self.notify)

    def notify(self):
        f = self.slot.get()
        with self.lock:
            self.samples.append((f["wall_s"] - f["slip_s"], f["tick"], f["mode"]))

    def between(self, t0, t1):
        with self.lock:
            return [s for s in self.samples if t0 <= s[0] <= t1]


def median_offset(samples, scale):
    """Median of (wall - slip) - simulated / scale over published OP slices: constant while
    simulated time keeps pace with the wall clock."""
    offsets = sorted(w - k / (TICKS_PER_S * scale) for w, k, mode in samples if mode == "OP")
    assert offsets, "no OP slice published in the window"
    return offsets[len(offsets) // 2]


def run_for(pacer, seconds):
    time.sleep(seconds)


@pytest.mark.parametrize("scale", [1, 20])
def test_no_drift_over_seconds(scale):
    d = FakeDriver(scale)
    slot = LatestSlot()
    rec = Recorder(slot)
    p = Pacer(d, slot)
    p.start()
    run_for(p, 3.0)
    p.stop()
    op = [s for s in rec.samples if s[2] == "OP"]
    w0, k0, _ = op[0]
    # wall time (less the slip the pacer reported for re-anchors on overrun: the shared test
    # box stalls now and then) against simulated time / scale, at every published slice; the
    # first slice is only a reference, cancelled in the difference of the thirds' medians
    third = len(op) // 3
    first = sorted((w - w0) - (k - k0) / (TICKS_PER_S * scale) for w, k, _ in op[:third])
    last = sorted((w - w0) - (k - k0) / (TICKS_PER_S * scale) for w, k, _ in op[-third:])
    # the typical slice is on time: published within 1 ms of its deadline (the pacer's own
    # lateness, publish time - deadline, of every slice)
    assert p.stats.as_dict()["run_p50_ms"] < 1.0, p.stats.as_dict()
    # absolute deadlines: no drift (the offset does not grow from the first third to the last)
    assert abs(last[len(last) // 2] - first[len(first) // 2]) < 0.001
    # (the median offsets above also fix the rate: a time scale off by 1 % would move the
    # offset by 20 ms between the thirds; the last slice alone may be up to 50 ms late)
    wall = op[-1][0] - w0
    assert len(op) / wall > 50  # 80 Hz slices (fewer if the box stalled)
    assert d.flown == d.tick


def test_hold_and_ts_reanchor_never_fast_forward():
    d = FakeDriver(1)
    slot = LatestSlot()
    rec = Recorder(slot)
    p = Pacer(d, slot)
    p.start()
    time.sleep(0.5)
    p.call(lambda: setattr(d, "mode", "HOLD")).result()
    held_tick = d.tick
    time.sleep(1.0)
    assert d.tick == held_tick  # HOLD: time stands still
    p.call(lambda: setattr(d, "mode", "OP")).result()
    t_op = wall_clock()
    time.sleep(0.5)
    after, t_after = d.tick, wall_clock()
    # the resume continued from the held tick at 1x: never more than the wall time since OP
    # flown (a slice, 12.5 ms, may be computed ahead of its deadline), not the 1.5 s since HOLD
    flown = (after - held_tick) / TICKS_PER_S
    assert flown <= (t_after - t_op) + 0.02
    # and at 1x from there: each published slice's (wall - reported slip) - simulated time since
    # OP stays near 0, judged on the median over the slices of that 0.5 s. One sample of the
    # tick was not enough: a stall of the box at that instant, before the pacer has noticed and
    # reported it, counted as lost time (CI: 0.4375 s flown of 0.5). A fast-forward over the
    # 1.0 s of HOLD would put the median at -1.0 s; a resume the starved box delays puts it
    # above 0 (measured +41 ms with two busy processes alongside), hence the asymmetric bound.
    resumed = rec.between(t_op, t_after)
    offsets = sorted((w - t_op) - (k - held_tick) / TICKS_PER_S for w, k, mode in resumed if mode == "OP")
    assert len(offsets) > 10, resumed
    assert -0.03 < offsets[len(offsets) // 2] < 0.2, offsets
    # TS (1x -> 20x) takes effect at the next frame boundary; the clock re-anchors there
    p.call(lambda: setattr(d, "pending_scale", 20)).result()
    time.sleep(0.4)
    t_mark = wall_clock()
    time.sleep(1.0)
    after_ts = rec.between(t_mark, t_mark + 1.0)
    # 20x from the anchor: the offset wall - simulated/20 stays put from the first half of the
    # second to the second half (at 1x it would fall 0.475 s; a 3% rate error, 15 ms)
    half = len(after_ts) // 2
    first_half = median_offset(after_ts[:half], 20)
    second_half = median_offset(after_ts[half:], 20)
    assert abs(second_half - first_half) < 0.015
    p.stop()
    st = p.stats.as_dict()
    assert st["reanchors"] >= 4
    assert d.flown == d.tick
    # after the resume the slices keep to one schedule: offsets wall - simulated within 2 ms of
    # their median (against the median, not the first slice, which the shared box may have held
    # up: one late sample must not shift the reference of all the others)
    samples = [s for s in rec.between(t_op, t_op + 0.4) if s[2] == "OP"]
    offsets = sorted(w - k / TICKS_PER_S for w, k, _ in samples)
    centre = offsets[len(offsets) // 2]
    deviations = sorted(abs(o - centre) for o in offsets)
    assert len(samples) > 10 and deviations[len(deviations) // 2] < 0.002


def test_overrun_counted_reanchored_never_skipped():
    d = FakeDriver(20)
    slot = LatestSlot()
    rec = Recorder(slot)
    p = Pacer(d, slot)
    p.start()
    time.sleep(0.3)
    t_stall = wall_clock()
    p.call(lambda: setattr(d, "stall_once_s", 0.120)).result()
    time.sleep(0.6)
    t_late = wall_clock()
    time.sleep(0.6)
    p.stop()
    st = p.stats.as_dict()
    assert st["overruns"] >= 1 and st["overrun_reanchors"] >= 1
    assert st["slip_s"] >= 0.1  # the lag given up, reported
    assert st["max_ms"] > 100
    assert d.flown == d.tick  # no simulated time skipped
    # No fast-forward to make it up: wall time less the reported slip, against simulated
    # time / 20, keeps the offset it had before the stall (medians, so a stall of the shared
    # test box elsewhere does not decide it). Making up the 120 ms would move it by 0.12 s.
    before = median_offset(rec.between(0.0, t_stall), 20)
    after = median_offset(rec.between(t_late, t_late + 0.6), 20)
    assert abs(after - before) < 0.02


def test_slice_ticks_whole_analog_steps():
    # 12.5 ms of wall time: 1/80 s of simulated time at 1x, 1/4 s at 20x
    assert slice_ticks(1, 12.5) == TICKS_PER_S // 80 and slice_ticks(20, 12.5) == TICKS_PER_S // 4
    assert (TICKS_PER_S // 10) % slice_ticks(1, 12.5) == 0 and TICKS_PER_S % slice_ticks(20, 12.5) == 0
    assert slice_ticks(1, 0.1) == 50  # at least one analog step
    assert slice_ticks(1, 12.5, analog_ticks=64) % 64 == 0  # a 1 ms step: whole steps
