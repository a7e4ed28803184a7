"""The predictor display's feed (issue 7 item 2): while a session flies, a worker *process*
repeatedly flies the vehicle ahead from its present digital state, in fast time, over a fan of
bank angles (``sim_core.studies.predictor.predict``: beta held, alpha flown to the TRFCS's
program alpha_ref(V) in auto and manual, held in fixed mode and in the 3dof model), and the
server publishes the predicted landing footprint and the end point of the present controls as
a ``footprint`` message (docs/protocol.md).

It never touches the pacing loop's time:

* the computation runs in a separate process (``multiprocessing``, ``spawn`` context: the
  server has threads, so no ``fork``), under SCHED_IDLE (nice +10 where that is refused), so
  it neither holds the server's GIL nor competes with the core thread for a CPU; refreshes are
  spaced ``interval_s`` apart (0.45 s: ~2.2 a second);
* the state is taken in the core thread as a command between slices (``Core.call``): a copy
  of the digital section's three small vectors (state, held inputs, parameters: ~35 floats) and
  the frame clock, a few microseconds;
* latest-wins both ways: one request is in flight at a time, and the state sent is captured
  just before it is sent, so no stale state ever waits in a queue; each client gets the newest
  footprint through a one-slot mailbox (cockpit/server.py);
* the worker's start-up (importing numpy / numba, loading the cached kernels: ~1-2 s) happens
  in the feeder thread, and its death (killed, crashed, hung past ``REPLY_TIMEOUT_S``) is
  noticed there: the feed restarts it after a back-off (1 s doubling to 30 s) and the session
  flies on without footprints meanwhile (``status.predictor`` says so).

The state the fan starts from: the digital section's state vector is integrated a frame ahead
(the HYDAC's digital computed frame k+1 while the analog flew frame k), so between frames it
is the state at the *next* frame tick (``D_NEXT_FRAME_TICK``) with the attitude the A-D gave it
at the last frame boundary. The fan flies from there with frames of ``dlt_s`` (1 s by default,
whatever the session's own DLT) to the scenario's TF or its stop conditions.
"""

from __future__ import annotations

import math
import os
import signal
import threading
import time
from collections import deque

import numpy as np

from cockpit.pacing import wall_clock
from sim_core.digital import state as S
from sim_core.dos.timing import TICKS_PER_S
from sim_core.geometry import distance_nm

DEFAULT_BANKS_DEG = tuple(float(b) for b in range(-75, 76, 15))  # -75 .. +75 in 15 deg steps: 11
# at most ~2.2 refreshes a second: each costs 10-25 ms of the worker's CPU, and at 4 a second
# the pacing overruns rose measurably (benchmarks/bench_predictor.py; docs/protocol.md)
DEFAULT_INTERVAL_S = 0.45
DEFAULT_DLT_S = 1.0
WORKER_NICE = 10
READY_TIMEOUT_S = 60.0
REPLY_TIMEOUT_S = 10.0
WARM_TIMEOUT_S = 180.0  # the first reply after a setup (the kernels' load or compile)
BACKOFF_S = (1.0, 30.0)


# ------------------------------------------------------------------ the state (core thread)


def capture_state(driver) -> dict | None:
    """The state the predictor flies from, copied (call in the core thread). None when there is
    nothing to predict: the run has ended, a fault stands, or the state is not finite."""
    from sim_core.dos.modes import Mode

    if driver is None or driver.fault_message is not None:
        return None
    ex = driver.ex
    if ex.mode == Mode.END:
        return None
    m = ex.machine
    if m.kind == "hybrid":
        from sim_core.machine_kernel import D_NEXT_FRAME_TICK

        hm = m.m
        st = hm.setup
        tick = int(hm.dos[D_NEXT_FRAME_TICK]) if hm.started else int(hm.tick)
    else:
        st = m.setup
        tick = int(m.tick)
    x, u, p = st.state.copy(), st.inputs.copy(), st.params.copy()
    if not (np.isfinite(x).all() and np.isfinite(u).all()):
        return None
    # alpha: the TRFCS flies about its program alpha_ref(V) in auto and manual, so the fan does;
    # held in fixed mode and in the 3dof model, whose alpha is held anyway
    from sim_core.analog import state as Y
    from sim_core.digital.flight import ALPHA_HELD

    program = (ALPHA_HELD, ALPHA_HELD)
    if m.kind == "hybrid" and int(hm.inp[Y.I_CONTROL_MODE]) != Y.CONTROL_FIXED:
        program = hm.alpha_program
    sc = ex.scenario
    return {
        "setup_key": (id(driver), driver.generation, id(m)),
        "x": x, "u": u, "p": p, "tick": tick, "end_tick": int(sc.end_tick),
        "stop_altitude_ft": float(sc.stop_altitude_ft), "stop_velocity_fps": float(sc.stop_velocity_fps),
        # constant for the machine's life: references, pickled by the feeder only when the key changes
        "tables": (*st.flight_tables(), *program),
        "alpha": "program" if program[0] is not ALPHA_HELD else "held",
        "mode": ex.mode.name, "source": driver.kind, "scenario": sc.name,
        "target": (float(sc.target_lat_deg), float(sc.target_lon_deg)),
        "session_t_s": ex.t_s, "captured_wall": wall_clock(),
    }


def state_for_json(snap: dict | None) -> dict | None:
    if snap is None:
        return None
    return {"tick": snap["tick"], "t_s": snap["tick"] / TICKS_PER_S, "x": snap["x"].tolist(), "u": snap["u"].tolist(),
            "p": snap["p"].tolist(), "end_tick": snap["end_tick"], "mode": snap["mode"], "source": snap["source"]}


# ------------------------------------------------------------------------- the worker process


def _point(lp, target, radius_ft) -> dict:
    """One predicted end point; its miss distance on the sphere of the run's Earth (the radius
    of the state's parameters)."""
    d = {"bank_deg": lp.bank_deg, "alpha_deg": lp.alpha_deg, "lat_deg": lp.lat_deg, "lon_deg": lp.lon_deg,
         "t_s": lp.t_s, "h_ft": lp.h_ft, "v_fps": lp.v_fps, "end_reason": lp.end_reason}
    if all(math.isfinite(v) for v in (lp.lat_deg, lp.lon_deg)):
        d["miss_nm"] = distance_nm(lp.lat_deg, lp.lon_deg, *target, radius_ft)
    else:
        d["miss_nm"] = None
    return d


def _lower_priority(nice: int) -> str:
    """The worker only gets the CPU time nothing else wants: SCHED_IDLE on Linux (any normal
    thread that wakes - the core thread after its sleep - preempts it at once), else nice."""
    if nice and hasattr(os, "sched_setscheduler") and hasattr(os, "SCHED_IDLE"):
        try:
            os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
            return "SCHED_IDLE"
        except (OSError, AttributeError):
            pass
    if nice:
        try:
            os.nice(nice)
            return f"nice {nice}"
        except OSError:
            pass
    return "normal"


def worker_main(conn, nice: int = WORKER_NICE):
    """The worker process: answers ``setup`` (the tables) and ``predict`` (a state) requests, one
    at a time, until ``stop`` or the server's end of the pipe closes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C at the terminal is the server's to handle
    t0 = time.perf_counter()
    policy = _lower_priority(nice)
    from sim_core.studies.predictor import predict

    tables = None
    conn.send({"kind": "ready", "pid": os.getpid(), "import_s": time.perf_counter() - t0, "policy": policy})
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        kind = msg.get("kind")
        if kind == "stop":
            return
        if kind == "setup":
            # the same array flags as the server's (its tables are read-only): numba's cache is
            # keyed by them, and a writeable copy would be a new signature, compiled (~3 s)
            tables = msg["tables"]
            for arr, writeable in zip(tables, msg["writeable"]):
                if isinstance(arr, np.ndarray) and not writeable:
                    arr.setflags(write=False)
            try:  # load the kernels now (numba's cache), not in the first footprint: one frame flown
                w = msg["warm"]
                predict(w["x"], w["u"], w["p"], w["tick"], TICKS_PER_S, w["tick"] + TICKS_PER_S, 0.0, 0.0, *tables, banks_deg=(0.0,))
            except Exception:
                pass
            continue
        if kind != "predict":
            continue
        t1 = time.perf_counter()
        c1 = time.process_time()
        try:
            if tables is None:
                raise RuntimeError("no setup received")
            frame_ticks = int(round(msg["dlt_s"] * TICKS_PER_S))
            pred = predict(msg["x"], msg["u"], msg["p"], msg["tick"], frame_ticks, msg["end_tick"],
                           msg["stop_altitude_ft"], msg["stop_velocity_fps"], *tables, banks_deg=msg["banks_deg"])
            target, radius_ft = msg["target"], float(msg["p"][S.P_RE_FT])
            reply = {"kind": "footprint", "req": msg["req"], "points": [_point(lp, target, radius_ft) for lp in pred.fan],
                     "current": _point(pred.current, target, radius_ft), "compute_ms": (time.perf_counter() - t1) * 1e3,
                     "cpu_ms": (time.process_time() - c1) * 1e3}
        except Exception as exc:  # the feed reports it; the worker stays
            reply = {"kind": "error", "req": msg.get("req"), "error": repr(exc)}
        try:
            conn.send(reply)
        except (EOFError, OSError):
            return


# ------------------------------------------------------------------- the feed (server process)


class PredictorFeed:
    """The feeder thread in the server process: captures the state through ``capture()`` (a
    callable returning a concurrent.futures.Future of ``capture_state``'s dict), has the worker
    fly it, and hands each footprint message to ``publish(msg)`` (thread-safe)."""

    def __init__(self, capture, publish, banks_deg=DEFAULT_BANKS_DEG, interval_s: float = DEFAULT_INTERVAL_S,
                 dlt_s: float = DEFAULT_DLT_S, enabled: bool = True, nice: int = WORKER_NICE):
        self.capture = capture
        self.publish = publish
        self.banks_deg = tuple(float(b) for b in banks_deg)
        self.interval_s = float(interval_s)
        self.dlt_s = float(dlt_s)
        self.nice = nice
        self.enabled = bool(enabled)
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._thread = None
        self._lock = threading.Lock()
        self.proc = None
        self.conn = None
        self.pid = None
        self.state = "off" if not enabled else "starting"
        self.error = None
        self.refreshes = 0
        self.errors = 0
        self.starts = 0
        self.deaths = 0
        self.startup_s = None
        self.policy = None
        self._fails = 0
        self._next_start = 0.0
        self._setup_tables = None  # the tables the worker has (kept alive here: compared by identity)
        self._last_ident = None
        self._req = 0
        self._times = deque(maxlen=64)
        self.compute_ms = deque(maxlen=256)
        self.cpu_ms = deque(maxlen=256)
        self.cycle_ms = deque(maxlen=256)  # capture -> publish
        self.last = None

    # -- control ------------------------------------------------------------------------------
    def start(self):
        self._thread = threading.Thread(target=self._run, name="trfcs-predictor-feed", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 5.0):
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout)
        self._stop_worker()

    def set_enabled(self, on: bool):
        self.enabled = bool(on)
        if not on:
            self.state = "off"
        self._wake.set()

    # -- read-outs ----------------------------------------------------------------------------
    def refresh_hz(self) -> float:
        t = list(self._times)
        now = wall_clock()
        t = [x for x in t if now - x < 10.0]
        if len(t) < 2 or now - t[-1] > 2.0:
            return 0.0
        return (len(t) - 1) / (t[-1] - t[0])

    def status(self) -> dict:
        comp = list(self.compute_ms)
        cyc = list(self.cycle_ms)
        return {"enabled": self.enabled, "state": self.state, "pid": self.pid, "refreshes": self.refreshes,
                "refresh_hz": self.refresh_hz(), "compute_ms_last": comp[-1] if comp else None,
                "compute_ms_p50": float(np.median(comp)) if comp else None,
                "compute_ms_max": max(comp) if comp else None,
                "cpu_ms_p50": float(np.median(self.cpu_ms)) if self.cpu_ms else None,
                "cycle_ms_p50": float(np.median(cyc)) if cyc else None, "starts": self.starts,
                "deaths": self.deaths, "errors": self.errors, "error": self.error, "startup_s": self.startup_s, "policy": self.policy,
                "banks_deg": list(self.banks_deg), "dlt_s": self.dlt_s, "interval_s": self.interval_s,
                "alpha": self.last["alpha"] if self.last else None}

    # -- the worker -----------------------------------------------------------------------------
    def _start_worker(self) -> bool:
        import multiprocessing as mp

        self.state = "starting"
        t0 = wall_clock()
        try:
            ctx = mp.get_context("spawn")
            parent, child = ctx.Pipe(duplex=True)
            proc = ctx.Process(target=worker_main, args=(child, self.nice), name="trfcs-predictor", daemon=True)
            proc.start()
            child.close()
        except Exception as exc:
            self._failed(f"worker start failed: {exc!r}")
            return False
        self.proc, self.conn, self.pid = proc, parent, proc.pid
        self.starts += 1
        deadline = t0 + READY_TIMEOUT_S
        while not self._stop.is_set():
            try:
                if parent.poll(0.1):
                    msg = parent.recv()
                    if msg.get("kind") == "ready":
                        self.policy = msg.get("policy")
                        break
            except (EOFError, OSError):
                self._died("worker died while starting")
                return False
            if not proc.is_alive():
                self._died(f"worker exited while starting (code {proc.exitcode})")
                return False
            if wall_clock() > deadline:
                self._died("worker did not start in time")
                return False
        if self._stop.is_set():
            return False
        self.startup_s = wall_clock() - t0
        self._setup_tables = None
        self.state = "running"
        self.error = None
        return True

    def _stop_worker(self):
        proc, conn = self.proc, self.conn
        self.proc = self.conn = None
        self.pid = None
        if conn is not None:
            try:
                conn.send({"kind": "stop"})
            except Exception:
                pass
        if proc is not None:
            proc.join(2.0)
            if proc.is_alive():
                proc.terminate()
                proc.join(2.0)
            if proc.is_alive():
                proc.kill()
                proc.join(1.0)
        if conn is not None:
            try:
                conn.close()
            except Exception:
                pass

    def _failed(self, message):
        self.error = message
        self._fails += 1
        lo, hi = BACKOFF_S
        self._next_start = wall_clock() + min(hi, lo * 2 ** (self._fails - 1))
        self.state = "restarting"

    def _died(self, message):
        self.deaths += 1
        self._stop_worker()
        self._failed(message)

    def _same_tables(self, tables) -> bool:
        old = self._setup_tables
        if old is None or len(old) != len(tables):
            return False
        return all((a is b) if isinstance(a, np.ndarray) else (a == b) for a, b in zip(old, tables))

    # -- the loop -------------------------------------------------------------------------------
    def _sleep(self, seconds):
        if seconds > 0:
            self._wake.wait(seconds)
            self._wake.clear()

    def _run(self):
        while not self._stop.is_set():
            try:
                self._cycle()
            except Exception as exc:  # never let the feed die silently; the session goes on
                self.error = f"feed error: {exc!r}"
                self._sleep(1.0)

    def _cycle(self):
        if not self.enabled:
            if self.proc is not None:
                self._stop_worker()
            self.state = "off"
            self._sleep(0.5)
            return
        if self.proc is None or not self.proc.is_alive():
            if self.proc is not None:
                self._died(f"worker exited (code {self.proc.exitcode})")
                return
            if wall_clock() < self._next_start:
                self._sleep(min(0.5, self._next_start - wall_clock()))
                return
            if not self._start_worker():
                return
        t_cycle = wall_clock()
        try:
            snap = self.capture().result(timeout=2.0)
        except Exception:
            self._sleep(0.2)
            return
        # (the tables' ids are safe to compare: the last ones sent are kept alive by _setup_tables)
        # the mode is part of a state's identity: a HOLD that lands on the frame last predicted in
        # OP still gets its own footprint, marked HOLD (the pages and tests read the mode from it)
        ident = None if snap is None else (
            snap["setup_key"], tuple(id(a) for a in snap["tables"] if isinstance(a, np.ndarray)), snap["tick"],
            snap["mode"], snap["x"].tobytes(), snap["u"].tobytes(), snap["p"].tobytes())
        if snap is None or ident == self._last_ident:
            self._sleep(0.05)  # nothing new (HOLD, IC, END): look again soon
            return
        conn = self.conn
        self._req += 1
        req = self._req
        warming = not self._same_tables(snap["tables"])
        try:
            if warming:
                conn.send({"kind": "setup", "tables": snap["tables"],
                           "writeable": [bool(getattr(a, "flags", None) is None or a.flags.writeable)
                                         for a in snap["tables"]],
                           "warm": {k: snap[k] for k in ("x", "u", "p", "tick")}})
                self._setup_tables = snap["tables"]
            conn.send({"kind": "predict", "req": req, "x": snap["x"], "u": snap["u"], "p": snap["p"],
                       "tick": snap["tick"], "end_tick": snap["end_tick"],
                       "stop_altitude_ft": snap["stop_altitude_ft"], "stop_velocity_fps": snap["stop_velocity_fps"],
                       "dlt_s": self.dlt_s, "banks_deg": self.banks_deg, "target": snap["target"]})
        except (EOFError, OSError, BrokenPipeError) as exc:
            self._died(f"worker gone: {exc!r}")
            return
        reply = None
        # after a setup the worker first loads (or, with a cold numba cache, compiles: ~12 s at
        # full priority, longer at SCHED_IDLE on a busy machine) the kernels: a hung worker is
        # judged on the start-up allowance there, on REPLY_TIMEOUT_S once it is warm
        deadline = wall_clock() + (WARM_TIMEOUT_S if warming else REPLY_TIMEOUT_S)
        while reply is None:
            if self._stop.is_set():
                return
            try:
                if conn.poll(0.1):
                    msg = conn.recv()
                    if msg.get("req") == req:
                        reply = msg
                    continue
            except (EOFError, OSError) as exc:
                self._died(f"worker died: {exc!r}")
                return
            if not self.proc.is_alive():
                self._died(f"worker exited (code {self.proc.exitcode})")
                return
            if wall_clock() > deadline:
                self._died("worker did not answer in time (killed)")
                return
        self._last_ident = ident
        if reply["kind"] != "footprint":
            self.errors += 1
            self.error = reply.get("error")
            self._sleep(self.interval_s)
            return
        self._fails = 0
        now = wall_clock()
        msg = {"type": "footprint", "t_s": snap["tick"] / TICKS_PER_S, "tick": snap["tick"],
               "session_t_s": snap["session_t_s"], "mode": snap["mode"], "source": snap["source"],
               "scenario": snap["scenario"], "alpha": snap["alpha"], "dlt_s": self.dlt_s,
               "target": {"lat_deg": snap["target"][0], "lon_deg": snap["target"][1]},
               "points": reply["points"], "current": reply["current"], "compute_ms": reply["compute_ms"],
               "cpu_ms": reply.get("cpu_ms"),
               "age_ms": (now - snap["captured_wall"]) * 1e3, "seq": self.refreshes + 1, "wall_s": now}
        self.refreshes += 1
        self._times.append(now)
        self.compute_ms.append(reply["compute_ms"])
        self.cpu_ms.append(reply.get("cpu_ms") or 0.0)
        self.cycle_ms.append(msg["age_ms"])
        self.last = msg
        try:
            self.publish(msg)
        except Exception:
            pass
        self._sleep(self.interval_s - (wall_clock() - t_cycle))


__all__ = ["DEFAULT_BANKS_DEG", "PredictorFeed", "capture_state", "state_for_json", "worker_main"]
