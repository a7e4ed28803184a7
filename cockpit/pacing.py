"""The pacing loop: simulated time follows the wall clock x the time scale.

This is the only module of the cockpit that reads the wall clock (``wall_clock`` and
``timestamp``; everything else asks it). The loop runs in one dedicated thread (the "core
thread") that alone touches the simulation (an ``Executive`` behind a *driver*, see
cockpit/session.py); the asyncio server talks to it through a command queue and receives its
frames through a latest-wins slot.

Slices. The core is advanced in slices of ``slice_ms`` of wall time (12.5 ms by default: 800
ticks = 12.5 ms of simulated time at 1x, 16,000 ticks = 0.25 s at 20x), a whole number of ticks and
of analog steps, never straddling a digital frame boundary (T1). After each slice the loop takes
the machine's present state - the analog channels as they are now, the digital channels as held
since the last frame, the way the HYDAC's D-A channels held them - and publishes it, so the
meters move at 80 Hz although the digital frames come at 10 Hz (1x) or 20 Hz (20x).

Deadlines. A slice ending at tick k is due at ``anchor_wall + (k - anchor_tick) / (64000 x
scale)``: absolute, so no error accumulates from summed sleeps. The loop computes the slice
first (ahead of time), then *sleeps* until the deadline (blocking on the command queue, so a
command wakes it at once; no busy-wait and no final spin: Linux wakes a timed wait within about
0.1 ms, well under a slice, and spinning in Python would hold the GIL against the server) and
publishes. Lateness = publish time - deadline, measured for every slice.

Catch-up policy (stated, and reported, never hidden):
  * simulated time is never skipped: every tick is integrated;
  * a slice finished late is published at once, and the loop continues against the same
    anchor, so a short stall is caught up by running the next slices back to back;
  * a slice late by more than one slice period is an **overrun** (counted);
  * late by more than ``max_lag_slices`` (4, = 50 ms) the loop does not try to catch up: it
    counts a **re-anchor on overrun**, adds the lag to ``slip_s`` (simulated time now runs
    that much behind the wall clock: reported, not made up by fast-forwarding) and anchors the
    clock at the present instant.
The clock is also re-anchored whenever the driver's *anchor key* changes: on HOLD (leaving and
re-entering OP), TS (a new time scale: anchored at the boundary where it takes effect), IC,
TIC, a new scenario and the start or end of a replay. So a resume never fast-forwards.
"""

from __future__ import annotations

import datetime as _dt
import logging
import math
import os
import queue
import threading
import time
import traceback
from collections import deque
from concurrent.futures import Future

import numpy as np

from sim_core.dos.timing import TICKS_PER_S

log = logging.getLogger("cockpit.pacing")

DEFAULT_SLICE_MS = 12.5
DEFAULT_MAX_LAG_SLICES = 4
IDLE_PUBLISH_S = 0.05  # out of OP the frame (frozen) is republished at 20 Hz
CORE_NICE = -10  # the core thread's nice value when the OS allows it (0: leave it alone)
WINDOW = 4096
HIST_BIN_S = 1e-4
HIST_BINS = 1000  # lateness samples kept for the percentiles (~50 s at 80 Hz)
# commands waiting for the core thread: each websocket connection has at most one in flight
# (the server awaits it before reading the next message), the pilot's inputs are coalesced,
# so this is reached only by a fault; past it a command is refused (CoreBusy), never queued
COMMAND_QUEUE_MAX = 256


class CoreBusy(RuntimeError):
    """The core's command queue is full: the command is refused, nothing is queued."""


def wall_clock() -> float:
    """The monotonic high-resolution wall clock (seconds, arbitrary origin; CLOCK_MONOTONIC on
    Linux, so comparable between processes on one machine)."""
    return time.perf_counter()


def timestamp() -> str:
    """Local calendar time for run folder names, e.g. 20250101-120000."""
    return _dt.datetime.now().strftime("%Y%m%d-%H%M%S")


def slice_ticks(time_scale: int, slice_ms: float, analog_ticks: int = 50) -> int:
    """Ticks of simulated time in one slice of ``slice_ms`` wall time at ``time_scale``: a
    whole number of analog steps (at least one)."""
    ticks = round(slice_ms * 1e-3 * time_scale * TICKS_PER_S / analog_ticks) * analog_ticks
    return max(analog_ticks, int(ticks))


class PacingStats:
    """Lateness per slice (p50, p99, max), overruns, re-anchors, slip and drift."""

    def __init__(self, slice_s: float):
        self.slice_s = slice_s
        self.lateness = deque(maxlen=WINDOW)
        self.compute = deque(maxlen=WINDOW)
        self.slices = 0
        self.overruns = 0  # slices published more than one slice period late
        self.late_slices = 0  # slices published more than 2 ms late (information)
        self.overrun_reanchors = 0
        self.reanchors = 0  # every re-anchor (HOLD, TS, IC, TIC, scenario, replay, overrun)
        self.slip_s = 0.0  # wall time given up by re-anchors on overrun
        self.max_lateness_s = 0.0
        self.max_compute_s = 0.0
        self.drift_s = 0.0  # wall elapsed - simulated elapsed / scale at the last slice
        self.anchored_sim_s = 0.0  # simulated time flown since the last anchor
        self.published = 0
        self.started_wall = wall_clock()
        # whole-run lateness histogram: 0.1 ms bins to 100 ms, and one bin beyond
        self.hist = np.zeros(HIST_BINS + 1, dtype=np.int64)
        self._rate_t = deque(maxlen=256)

    def record(self, lateness_s: float, compute_s: float, drift_s: float, anchored_sim_s: float):
        self.slices += 1
        self.lateness.append(lateness_s)
        self.hist[min(HIST_BINS, max(0, int(lateness_s / HIST_BIN_S)))] += 1
        self.compute.append(compute_s)
        self.max_lateness_s = max(self.max_lateness_s, lateness_s)
        self.max_compute_s = max(self.max_compute_s, compute_s)
        if lateness_s > self.slice_s:
            self.overruns += 1
        if lateness_s > 0.002:
            self.late_slices += 1
        self.drift_s = drift_s
        self.anchored_sim_s = anchored_sim_s

    def published_at(self, now: float):
        self.published += 1
        self._rate_t.append(now)

    def publish_hz(self) -> float:
        t = self._rate_t
        if len(t) < 2 or t[-1] <= t[0]:
            return 0.0
        if wall_clock() - t[-1] > 0.5:  # stale: nothing published lately
            return 0.0
        return (len(t) - 1) / (t[-1] - t[0])

    def run_percentile(self, q: float) -> float:
        """Lateness percentile over every slice since start (from the histogram: the upper
        edge of its bin, so at most 0.1 ms high; inf if it lies beyond 100 ms)."""
        n = int(self.hist.sum())
        if n == 0:
            return 0.0
        k = int(np.searchsorted(np.cumsum(self.hist), q / 100.0 * n))
        return math.inf if k >= HIST_BINS else (k + 1) * HIST_BIN_S

    def as_dict(self) -> dict:
        lat = np.fromiter(self.lateness, float) if self.lateness else np.zeros(1)
        comp = np.fromiter(self.compute, float) if self.compute else np.zeros(1)
        ms = 1e3
        return {
            "slice_ms": self.slice_s * ms,
            "window": len(self.lateness),
            "slices": self.slices,
            "p50_ms": float(np.percentile(lat, 50)) * ms,
            "p99_ms": float(np.percentile(lat, 99)) * ms,
            "max_ms": self.max_lateness_s * ms,
            "run_p50_ms": self.run_percentile(50) * ms,
            "run_p99_ms": self.run_percentile(99) * ms,
            "run_p999_ms": self.run_percentile(99.9) * ms,
            "compute_p50_ms": float(np.percentile(comp, 50)) * ms,
            "compute_p99_ms": float(np.percentile(comp, 99)) * ms,
            "compute_max_ms": self.max_compute_s * ms,
            "overruns": self.overruns,
            "late_slices": self.late_slices,
            "overrun_reanchors": self.overrun_reanchors,
            "reanchors": self.reanchors,
            "slip_s": self.slip_s,
            "drift_ms": self.drift_s * ms,
            "anchored_sim_s": self.anchored_sim_s,
            "publish_hz": self.publish_hz(),
            "published": self.published,
            "policy": "never skip simulated time; late > 1 slice = overrun; late > "
                      f"{DEFAULT_MAX_LAG_SLICES} slices = re-anchor (slip reported)",
        }


class LatestSlot:
    """Latest-wins hand-off of frames from the core thread: ``put`` replaces the frame and
    calls each subscriber's ``notify`` (they must be cheap and thread-safe, e.g.
    loop.call_soon_threadsafe); ``get`` returns the newest frame (or None)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._frame = None
        self._subscribers = []

    def subscribe(self, notify):
        with self._lock:
            self._subscribers.append(notify)

    def unsubscribe(self, notify):
        with self._lock:
            if notify in self._subscribers:
                self._subscribers.remove(notify)

    def put(self, frame):
        with self._lock:
            self._frame = frame
            subs = list(self._subscribers)
        for notify in subs:
            try:
                notify()
            except Exception:  # a closed loop must not stop the core
                pass

    def get(self):
        with self._lock:
            return self._frame


class Pacer:
    """The core thread. ``driver`` (cockpit.session) must provide:

        running() -> bool             advance now? (OP, not faulted)
        time_scale -> int             1 or 20
        tick -> int                   present tick
        analog_ticks -> int           the analog step, in ticks
        anchor_key() -> tuple         the clock re-anchors when this changes
        next_target(slice_ticks)      the tick the next slice ends at (never past a boundary)
        advance(target)               fly to it (may raise: the driver's fault() is called)
        frame() -> dict               the frame to publish (t_s, row, mode ...)
        after_slice()                 fault checks, print-out, events
        idle()                        called about every IDLE_PUBLISH_S out of OP
        fault(message)                put the session in HOLD with a DUMP and tell the instructor

    Commands: ``call(fn)`` runs ``fn()`` in the core thread between slices and returns a
    concurrent.futures.Future with its result (or exception).
    """

    def __init__(self, driver, slot: LatestSlot, slice_ms: float = DEFAULT_SLICE_MS,
                 max_lag_slices: int = DEFAULT_MAX_LAG_SLICES, on_error=None, nice: int = CORE_NICE):
        self.driver = driver
        self.slot = slot
        self.slice_s = slice_ms * 1e-3
        self.slice_ms = slice_ms
        self.max_lag_s = max_lag_slices * self.slice_s
        self.stats = PacingStats(self.slice_s)
        self.commands: queue.Queue = queue.Queue(maxsize=COMMAND_QUEUE_MAX)
        self.on_error = on_error
        self._stop = threading.Event()
        self._thread = None
        self._anchor_key = None
        self.anchor_wall = wall_clock()
        self.anchor_tick = 0
        self.anchor_scale = 1
        self.seq = 0
        self.nice = nice
        self.priority_note = "normal"
        self.on_exit = None  # called in the core thread when its loop ends (Core.stop: close the session)

    # -- thread control ---------------------------------------------------------------------
    def start(self):
        self._thread = threading.Thread(target=self._run, name="trfcs-core", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> bool:
        """Ask the core thread to stop and wait up to ``timeout`` for it: True once it has
        ended (or never started), False if it is still running (e.g. inside a long seek)."""
        self._stop.set()
        try:
            self.commands.put_nowait(None)  # wakes a timed wait; a full queue is drained anyway
        except queue.Full:
            pass
        if self._thread is not None:
            self._thread.join(timeout)
        return not self.alive

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def call(self, fn) -> Future:
        fut: Future = Future()
        if self._stop.is_set():
            fut.set_exception(RuntimeError("the core is stopped"))
            return fut
        try:
            self.commands.put_nowait((fn, fut))
        except queue.Full:
            fut.set_exception(CoreBusy(f"the core is busy ({COMMAND_QUEUE_MAX} commands waiting): try again"))
        return fut

    # -- the loop ---------------------------------------------------------------------------
    def reanchor(self, now: float | None = None, overrun_lag: float | None = None):
        d = self.driver
        self.anchor_wall = wall_clock() if now is None else now
        self.anchor_tick = d.tick
        self.anchor_scale = d.time_scale
        self._anchor_key = d.anchor_key()
        self.stats.reanchors += 1
        if overrun_lag is not None:
            self.stats.overrun_reanchors += 1
            self.stats.slip_s += overrun_lag

    def deadline(self, tick: int) -> float:
        return self.anchor_wall + (tick - self.anchor_tick) / (TICKS_PER_S * self.anchor_scale)

    def _execute(self, item):
        fn, fut = item
        if not fut.set_running_or_notify_cancel():
            return
        try:
            fut.set_result(fn())
        except BaseException as exc:  # the caller gets it; the core goes on
            fut.set_exception(exc)

    def _drain(self):
        # at most a queue's worth per step: commands arriving meanwhile wait for the next one,
        # so a stream of them cannot keep the loop from flying
        for _ in range(COMMAND_QUEUE_MAX):
            try:
                item = self.commands.get_nowait()
            except queue.Empty:
                return
            if item is None:
                return
            self._execute(item)

    def _wait_until(self, deadline: float):
        """Sleep (blocked on the command queue) until ``deadline``, running commands that
        arrive meanwhile."""
        while not self._stop.is_set():
            remaining = deadline - wall_clock()
            if remaining <= 0:
                return
            try:
                item = self.commands.get(timeout=remaining)
            except queue.Empty:
                return
            if item is None:
                return
            self._execute(item)

    def _publish(self, frame, now):
        self.seq += 1
        frame["seq"] = self.seq
        frame["wall_s"] = now
        frame["slip_s"] = self.stats.slip_s
        self.slot.put(frame)
        self.stats.published_at(now)

    def _raise_priority(self):
        """Ask for a better share of the CPU for this thread only (Linux: a thread's nice value);
        needs CAP_SYS_NICE, and is harmlessly refused without it (the status says which)."""
        if not self.nice:
            return
        try:
            os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), self.nice)
            self.priority_note = f"nice {self.nice}"
        except (OSError, AttributeError) as exc:
            self.priority_note = f"normal (nice {self.nice} refused: {exc.__class__.__name__})"

    def _run(self):
        self._raise_priority()
        while not self._stop.is_set():
            try:
                self._step()
            except Exception as exc:  # never let the core thread die silently
                if self.on_error is not None:
                    self.on_error(exc, traceback.format_exc())
                try:
                    self.driver.fault(f"core loop error: {exc!r}")
                except Exception:  # a driver's fault() should not raise; if it does, say so and go on
                    log.exception("the driver's fault() raised")
                self._wait_until(wall_clock() + IDLE_PUBLISH_S)
        self._fail_waiting()
        if self.on_exit is not None:
            try:
                self.on_exit()
            except Exception:
                log.exception("the core's on_exit failed")

    def _fail_waiting(self):
        """Commands still queued when the loop ends are refused, not left waiting forever."""
        while True:
            try:
                item = self.commands.get_nowait()
            except queue.Empty:
                return
            if item is not None and item[1].set_running_or_notify_cancel():
                item[1].set_exception(RuntimeError("the core is stopped"))

    def _step(self):
        self._drain()
        d = self.driver
        d.after_slice()  # a command may have faulted the state (or changed the mode)
        if not d.running():
            if self._anchor_key != d.anchor_key():
                self.reanchor()
            d.idle()
            now = wall_clock()
            self._publish(d.frame(), now)
            self._wait_until(now + IDLE_PUBLISH_S)
            return
        if self._anchor_key != d.anchor_key():
            self.reanchor()
        start_tick = d.tick
        target = d.next_target(slice_ticks(self.anchor_scale, self.slice_ms, d.analog_ticks))
        t0 = wall_clock()
        try:
            d.advance(target)
        except Exception as exc:
            d.fault(f"exception in the core's advance at tick {d.tick}: {exc!r}")
            return
        d.after_slice()
        frame = d.frame()
        compute = wall_clock() - t0
        reached = d.tick
        if reached == start_tick and d.running() and self._anchor_key == d.anchor_key():
            return  # nothing flown (e.g. a boundary serviced): go round again
        deadline = self.deadline(reached)
        self._wait_until(deadline)
        now = wall_clock()
        late = now - deadline
        self._publish(frame, now)
        sim_s = (reached - self.anchor_tick) / TICKS_PER_S
        self.stats.record(late, compute, (now - self.anchor_wall) - sim_s / self.anchor_scale, sim_s)
        if self._anchor_key != d.anchor_key():
            # HOLD, TS, IC ... took effect at this boundary: anchor there (at the deadline when
            # on time, so a TS leaves no step in the clock)
            self.reanchor(now=deadline if late < self.max_lag_s else now)
        elif late > self.max_lag_s:
            self.reanchor(now=now, overrun_lag=late)


__all__ = ["COMMAND_QUEUE_MAX", "CoreBusy", "LatestSlot", "Pacer", "PacingStats", "slice_ticks", "timestamp", "wall_clock"]
