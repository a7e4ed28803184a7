"""The digital executive (seed 001, Figure 25) and the DOS mode control around one machine.

``Executive`` wraps a machine (the three-section ``HybridMachine``, or the digital section alone
for ``run.model = "3dof"``) and is the one way anything drives it: the batch runner, replay, and
later the real-time loop and the cockpit server. It keeps the mode (sim_core.dos.mode_control),
does what each pushbutton stands for, queues the pilot's and instructor's inputs and applies
them only at frame boundaries, types the TYTI / DUMP / results print-out, and journals every
input with the frame and tick at which it took effect (sim_core.recorder).

Time: simulated time advances only in OP, and only through ``advance`` / ``advance_until`` /
``run_to_end``. A frame boundary is a tick at which the next digital frame (telemetry frame) is
due; at a boundary the executive first applies the queued inputs, then the periodic DUMP if
T >= TT, then lets the kernel run the frame. ``frame`` in the journal is the number of telemetry
rows recorded before the input took effect (for the hybrid: the index of the row of the frame
starting at that boundary).
"""

from __future__ import annotations

import hashlib
import math
import time
from collections import deque
from dataclasses import replace

import numpy as np

from sim_core import printout
from sim_core import variables as C
from sim_core.analog import state as Y
from sim_core.digital import state as S
from sim_core.dos.mode_control import BUTTONS, ModeError, legal_buttons, next_mode
from sim_core.dos.modes import END_REASON_NAMES, EndReason, Mode
from sim_core.dos.timing import TICKS_PER_S, dlt_for_time_scale, ticks_from_seconds
from sim_core.inputs import CONTROL_MODE_NAMES, FAILURES, JET_FAILURES, PILOT_INPUT_RANGES
from sim_core.scenario import Scenario, ScenarioError, validate_initial
from sim_core.telemetry import peaks_of

# the pilot's continuous inputs: name -> (input index, scale to the machine unit, lo, hi); the
# names and ranges are sim_core.inputs'
_PILOT_INPUT_SLOTS = {"tdot_cmd_R_s": (Y.I_TDOT_CMD_R_S, 1.0), "bank_trim_deg": (Y.I_BANK_TRIM, math.pi / 180.0)}
PILOT_INPUTS = {name: (*_PILOT_INPUT_SLOTS[name], lo, hi) for name, (lo, hi) in PILOT_INPUT_RANGES.items()}
CONTROL_MODES = CONTROL_MODE_NAMES
# the analog's pilot and instructor inputs by name (I_TDOT_CMD_R_S -> "tdot_cmd_r_s"), for the DUMP records
INPUT_NAMES = dict(sorted(((k[2:].lower(), v) for k, v in vars(Y).items() if k.startswith("I_") and isinstance(v, int)),
                          key=lambda kv: kv[1]))
_MAX_CHUNK_ROWS = 4096


# ------------------------------------------------------------------------------------ machines


class _HybridAdapter:
    """The HYDAC's three sections (sim_core.machine.HybridMachine) under the executive."""

    kind = "hybrid"

    def __init__(self, scenario: Scenario):
        from sim_core.machine import HybridMachine

        self.m = HybridMachine(scenario)
        self.scenario = scenario
        self.final_tick = scenario.end_tick + 1  # the frame at T = TF is flown, as in HybridMachine.fly

    @property
    def tick(self):
        return self.m.tick

    def next_boundary(self):
        from sim_core.machine_kernel import D_NEXT_TELEMETRY_TICK

        return int(self.m.dos[D_NEXT_TELEMETRY_TICK])

    @property
    def frame_ticks(self):
        from sim_core.machine_kernel import MC_TELEMETRY_TICKS

        return int(self.m.mc[MC_TELEMETRY_TICKS])

    def check_frame_ticks(self, ticks):
        from sim_core.machine_kernel import MC_ANALOG_TICKS

        analog = int(self.m.mc[MC_ANALOG_TICKS])
        if ticks <= 0 or ticks % analog:
            return f"DLT {ticks / TICKS_PER_S:g} s is not a whole number of analog steps ({analog / TICKS_PER_S:g} s)"
        return None

    def set_frame_ticks(self, ticks):
        from sim_core.machine_kernel import MC_FRAME_TICKS, MC_TELEMETRY_TICKS

        self.m.mc[MC_TELEMETRY_TICKS] = ticks
        if self.scenario.fidelity != "ideal":  # ideal: the digital runs at every analog step anyway
            self.m.mc[MC_FRAME_TICKS] = ticks

    def finished(self):
        return self.m.tick >= self.final_tick

    def operate(self, end_tick, rows):
        return self.m.operate(end_tick, rows, 0, Mode.OP)

    def _kernel_args(self, arrays, tick, end_tick, rows):
        m, st = self.m, self.m.setup
        a = arrays
        return (tick, end_tick, a["mc"], a["setup.state"], a["setup.inputs"], a["setup.params"], a["dwork"],
                a["daux"], st.atm_h0_ft, st.atm_dh_ft, st.atm_columns, m.vehicle.fg1_x, m.vehicle.fg1_y,
                m.vehicle.fg2_x, m.vehicle.fg2_p, m.vehicle.fg2_y, st.profile_v_fps, st.profile_rtg_ft,
                st.profile_crtg_ft, a["y"], a["dy"], a["dy_prev"], a["w"], a["f"], a["f_pending"], a["inp"],
                a["ap"], a["sched"], a["trim_alpha_deg"], a["trim_de_deg"], a["jet_moments"], a["jet_flow"],
                a["dos"], a["c"], a["out"], a["scratch"], rows, 0, float(Mode.OP), m.started)

    def snapshot(self):
        """The telemetry row of the frame due now, computed on copies: the machine is untouched
        ("the digital goes through all computations with the exception of the integration")."""
        from sim_core.machine_kernel import D_NEXT_FRAME_TICK, D_NEXT_TELEMETRY_TICK, run_machine

        copies = {k: v.copy() for k, v in self.arrays().items()}
        copies["dos"][D_NEXT_FRAME_TICK] = copies["dos"][D_NEXT_TELEMETRY_TICK] = self.m.tick
        rows = np.zeros((1, C.N_CHANNELS))
        run_machine(*self._kernel_args(copies, self.m.tick, self.m.tick + 1, rows))
        return rows[0]

    def transfer_set(self):
        """TRA: one set of transfers with the master timer stopped: the 18 trajectory words
        (D-A), alpha, beta, mu to the digital (A-D) and one function-generator update; nothing
        integrated, no time passes."""
        from sim_core import machine_kernel as K
        from sim_core.machine_kernel import FS_ANGLE, FS_COEFF, MC_BITS
        from sim_core.dos.transfers import quantize

        m, st = self.m, self.m.setup
        veh = m.vehicle
        bits = int(m.mc[MC_BITS])
        t_s = m.tick / TICKS_PER_S
        K.translational_derivatives(st.state, st.inputs, st.params, st.atm_h0_ft, st.atm_dh_ft, st.atm_columns,
                                    veh.fg2_x, veh.fg2_p, veh.fg2_y, m.dwork[5], m.daux)
        K.fill_digital_channels(m.scratch, st.state, st.inputs, st.params, t_s, m.daux, st.profile_v_fps,
                                st.profile_rtg_ft, st.profile_crtg_ft)
        K.trajectory_words(st.state, st.params, m.daux, t_s, m.scratch, m.w, bits)
        alpha, beta, mu = K._attitude_now(m.y, m.c)
        de = m.y[Y.Y_DE]
        if bits > 0:
            alpha, beta, mu = (quantize(v, FS_ANGLE, bits) for v in (alpha, beta, mu))
            de = quantize(de, FS_ANGLE, bits)
        st.inputs[S.U_ALPHA_RAD], st.inputs[S.U_BETA_RAD], st.inputs[S.U_MU_RAD] = alpha, beta, mu
        K.function_generator(alpha, de, m.w[Y.W_MACH], veh.fg1_x, veh.fg1_y, veh.fg2_x, veh.fg2_p, veh.fg2_y, m.f)
        if bits > 0:
            for i in range(Y.N_FG):
                m.f[i] = quantize(m.f[i], FS_COEFF, bits)

    @property
    def inp(self):
        return self.m.inp

    @property
    def words(self):
        return self.m.w

    def arrays(self) -> dict:
        """Every array of the machine, by name (the state hash and the snapshot copies read it)."""
        m, st = self.m, self.m.setup
        out = {name: getattr(m, name) for name in (
            "mc", "dwork", "daux", "y", "dy", "dy_prev", "w", "f", "f_pending", "inp", "ap", "sched",
            "trim_alpha_deg", "trim_de_deg", "jet_moments", "jet_flow", "dos", "c", "out", "scratch")}
        out["setup.state"], out["setup.inputs"], out["setup.params"] = st.state, st.inputs, st.params
        out["counters"] = np.array([m.tick, m.started], dtype=np.int64)
        return out


class _DigitalAdapter:
    """The digital section alone (run.model = "3dof", attitude held): sim_core.digital.flight.

    Same contract as the hybrid: ``operate(end)`` records the frames that start before ``end``.
    The kernel writes a frame's row when it reaches the frame's tick, so the row of the frame
    due at a boundary already exists when the machine stops there."""

    kind = "3dof"

    def __init__(self, scenario: Scenario):
        from sim_core.prepare import digital_setup

        self.scenario = scenario
        self.setup = digital_setup(scenario)
        self.work = np.zeros((6, S.N_STATE))
        self.aux = np.zeros(S.N_AUX)
        self.tick = 0
        self._frame_ticks = scenario.frame_ticks
        self.reported = 0  # 1 once the row at the present tick is written
        self.final_tick = scenario.end_tick + 1
        self.inp = np.zeros(Y.N_INPUTS)  # no analog section: kept so failures have somewhere to go
        self.words = np.zeros(Y.N_WORDS)

    def _tables(self):
        return self.setup.flight_tables()

    def next_boundary(self):
        return self.tick

    @property
    def frame_ticks(self):
        return self._frame_ticks

    def check_frame_ticks(self, ticks):
        return None if ticks > 0 else "DLT must be positive"

    def set_frame_ticks(self, ticks):
        self._frame_ticks = ticks

    def finished(self):
        return self.tick + self._frame_ticks > self.scenario.end_tick

    def _report(self, row, x, u, p, work, aux):
        from sim_core.digital.flight import report_frame

        report_frame(row, x, u, p, self.tick, float(Mode.OP), *self._tables()[:6], *self._tables()[6:], work[5], aux)

    def operate(self, end_tick, rows):
        from sim_core.digital.flight import ALPHA_HELD, fly_digital

        st = self.setup
        n = 0
        if not self.reported:
            if rows.shape[0] == 0:
                return 0, EndReason.BUFFER_FULL
            self._report(rows[0], st.state, st.inputs, st.params, self.work, self.aux)
            self.reported = 1
            n = 1
        if self.tick >= end_tick or self.finished():
            return n, EndReason.TF
        fly_end = min(end_tick - 1 + self._frame_ticks, self.scenario.end_tick)
        n, reason, self.tick = fly_digital(st.state, st.inputs, st.params, self.tick, self._frame_ticks, fly_end,
                                           self.scenario.stop_altitude_ft, self.scenario.stop_velocity_fps,
                                           *self._tables(), rows, n, self.work, self.aux, ALPHA_HELD, ALPHA_HELD)
        return n, EndReason(reason)

    def snapshot(self):
        st = self.setup
        row = np.zeros(C.N_CHANNELS)
        self._report(row, st.state.copy(), st.inputs.copy(), st.params.copy(), self.work.copy(), self.aux.copy())
        return row

    def transfer_set(self):
        raise ModeError("TRA refused: the 3dof model has no analog section to transfer to")

    def arrays(self) -> dict:
        st = self.setup
        return {"setup.state": st.state, "setup.inputs": st.inputs, "setup.params": st.params, "work": self.work,
                "aux": self.aux, "inp": self.inp,
                "counters": np.array([self.tick, self._frame_ticks, self.reported], dtype=np.int64)}


def build_machine(scenario: Scenario):
    return _HybridAdapter(scenario) if scenario.model == "hybrid" else _DigitalAdapter(scenario)


def hash_arrays(arrays: dict) -> tuple[str, dict]:
    """sha256 of the whole machine state (every array, with its name, dtype and shape, in name
    order) and the digest of each array (to name the ones that differ)."""
    total = hashlib.sha256()
    each = {}
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h = hashlib.sha256()
        h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
        each[name] = h.hexdigest()
        total.update(name.encode() + b"=" + each[name].encode() + b";")
    return total.hexdigest(), each


# ----------------------------------------------------------------------------------- executive


def _coalesce_key(req: dict):
    """Requests that only set a value (a pilot input, the control switch) share a key per input:
    queued between two frame boundaries, only the newest of each is applied and journaled."""
    kind = req.get("kind")
    if kind == "input":
        return ("input", req.get("name"))
    if kind == "control":
        return ("control",)
    return None


class Executive:
    """Mode control and the digital executive around one machine (see the module docstring).

    ``recorder``: a sim_core.recorder.Recorder (or anything with ``entry(dict)``) that journals
    every applied or refused input, every DUMP and the end, as it happens.
    ``keep_journal``: also keep every journal entry and DUMP record in memory (``entries``,
    ``dumps``); False keeps only the last of each (the live server: its journal is the
    recorder's file, and a long session must not grow with every input).
    """

    def __init__(self, scenario: Scenario, recorder=None, keep_journal: bool = True):
        self.scenario = scenario
        self.recorder = recorder
        self.entries = [] if keep_journal else deque(maxlen=1)  # the journal, in memory
        self.listing: list[str] = []  # the teletype print-out (dump.txt)
        self.dumps = [] if keep_journal else deque(maxlen=1)
        self.dump_count = 0
        self.on_dump = None  # callback(record) for replay's verification
        self._chunks: list[np.ndarray] = []
        self.rows_recorded = 0
        self.flight_starts: list[int] = []  # the row at which each flight began (IC and TIC rebuild the machine)
        self.transfers = 0  # TRA transfer sets made
        self.da_presses = 0
        self.held_s = 0.0
        self._queue: list[dict] = []
        self._applied_at: dict = {}  # coalesce key -> (flight, tick) where it was last applied
        self._wall0 = time.perf_counter()
        # the mode after every request checked so far; IC and TIC requests already left it at
        # IC when they were checked, so rebuilding the machine must not reset it (requests queued
        # behind an IC were checked against the modes they will meet)
        self._pending_mode = Mode.IC
        self.journal_count = 0  # journal entries written (a keyframe records where it stands in the journal)
        self.keyframes = None  # a sim_core.keyframes.KeyframeStore: keyframes taken at serviced boundaries
        self._build()

    # -- set-up -----------------------------------------------------------------------------
    def _build(self):
        """Both sections at the initial condition of self.scenario (IC)."""
        if not self.flight_starts or self.flight_starts[-1] != self.rows_recorded:
            self.flight_starts.append(self.rows_recorded)
        self.machine = build_machine(self.scenario)
        self.mode = Mode.IC
        self.time_scale = self.scenario.time_scale
        self.end_reason = EndReason.RUNNING
        tp = self.scenario.dump_interval_s
        self._tp_ticks = ticks_from_seconds(tp, "run.dump_interval_s") if tp > 0 else 0
        self._next_dump_tick = 0 if self._tp_ticks else None  # TT: the first periodic dump at T = 0

    # -- read-outs ----------------------------------------------------------------------------
    @property
    def tick(self) -> int:
        return self.machine.tick

    @property
    def t_s(self) -> float:
        return self.machine.tick / TICKS_PER_S

    @property
    def dlt_s(self) -> float:
        return self.machine.frame_ticks / TICKS_PER_S

    @property
    def frame(self) -> int:
        return self.rows_recorded

    def at_boundary(self) -> bool:
        return self.machine.tick == self.machine.next_boundary()

    def boundary_at_or_after(self, tick: int) -> int:
        b, ft = self.machine.next_boundary(), self.machine.frame_ticks
        if b >= tick:
            return b
        return b + -(-(tick - b) // ft) * ft

    def legal_buttons(self):
        return legal_buttons(self._pending_mode)

    def status(self) -> dict:
        return {"mode": self.mode.name, "t_s": self.t_s, "tick": self.tick, "frame": self.frame,
                "dlt_s": self.dlt_s, "time_scale": self.time_scale, "buttons": list(self.legal_buttons()),
                "end_reason": END_REASON_NAMES.get(self.end_reason, self.end_reason.name.lower()),
                "queued": len(self._queue)}

    def state_hash(self) -> tuple[str, dict]:
        return hash_arrays(self.machine.arrays())

    def telemetry(self) -> np.ndarray:
        """Every telemetry row recorded (one per digital frame flown in OP), in order."""
        if not self._chunks:
            return np.zeros((0, C.N_CHANNELS))
        if len(self._chunks) > 1:
            self._chunks = [np.concatenate(self._chunks)]
        return self._chunks[0]

    def snapshot(self) -> np.ndarray:
        """The present telemetry row for the displays: in IC the IC outputs (the digital computes
        everything, integrates nothing), in HOLD the frozen values, in DA_TEST the test pattern;
        between boundaries in OP (live loop) the last recorded row."""
        if self.mode == Mode.DA_TEST:
            return self.da_test_frame()
        if self.mode == Mode.END or not self.at_boundary():
            rows = self.telemetry()
            row = rows[-1].copy() if len(rows) else self.machine.snapshot()
        else:
            row = self.machine.snapshot()
        row[C.CH_MODE] = float(self.mode)
        return row

    def da_test_frame(self) -> np.ndarray:
        """The D-A test pattern: every displayed channel at its meter's full scale, + on odd
        presses (display_max) and - on even ones (display_min), for the meters to swing to their
        stops (the seed's +/-100 V block)."""
        row = np.zeros(C.N_CHANNELS)
        high = self.da_presses % 2 == 1
        for i, v in enumerate(C.VARIABLES):
            if v.displayed:
                row[i] = v.display_max if high else v.display_min
        row[C.CH_T_S] = self.t_s
        row[C.CH_MODE] = float(Mode.DA_TEST)
        return row

    # -- inputs -------------------------------------------------------------------------------
    def press(self, button: str, values: dict | None = None, hold_s: float | None = None):
        """A pushbutton. Returns the lines typed (TYTI, DUMP) when applied at once, None when
        queued for the next frame boundary; ModeError when refused."""
        req = {"kind": "button", "button": button}
        if values is not None:
            req["values"] = values
        if hold_s is not None:
            req["hold_s"] = hold_s
        return self.submit(req)

    def set_input(self, name: str, value: float):
        """A pilot slider (tdot_cmd_R_s, bank_trim_deg), applied at the next frame boundary."""
        return self.submit({"kind": "input", "name": name, "value": value})

    def set_control(self, mode: str):
        """The auto / manual switch (or fixed attitude), applied at the next frame boundary."""
        return self.submit({"kind": "control", "value": mode})

    def set_failure(self, failure: str, jet: int | None = None, clear: bool = False):
        """An instructor failure (or its clearing), applied at the next frame boundary."""
        req = {"kind": "failure", "failure": failure, "clear": bool(clear)}
        if jet is not None:
            req["jet"] = jet
        return self.submit(req)

    def submit(self, req: dict):
        """Any input as a journal request. Checked now against the mode it will meet (the mode
        after everything already queued), applied now if the machine is stopped or at a frame
        boundary, else queued for the next one."""
        try:
            new_mode = self._check(req)
        except ModeError as exc:
            self._journal({"type": "refused", "request": req, "reasons": exc.messages})
            raise
        self._pending_mode = new_mode
        key = _coalesce_key(req)
        # in OP a value-setting input always waits in the queue, even at a boundary (the next
        # advance applies it there, at the same frame and tick): so a newer value of the same
        # input replaces it and the journal gets one entry per input per frame
        if self.mode != Mode.OP or (key is None and self.at_boundary()):
            self._flush_queue()
            return self._apply(req)
        if key is not None:
            self._queue = [q for q in self._queue if _coalesce_key(q) != key]
        self._queue.append(req)
        return None

    def _check(self, req) -> Mode:
        kind = req.get("kind")
        mode = self._pending_mode
        if kind == "button":
            button = req.get("button")
            new = next_mode(mode, button)
            if button == "TRA" and self.machine.kind != "hybrid":
                raise ModeError("TRA refused: the 3dof model has no analog section to transfer to")
            if button == "TS":
                scale = 1 if self.time_scale == 20 else 20
                reason = self.machine.check_frame_ticks(ticks_from_seconds(dlt_for_time_scale(scale)))
                if reason:
                    raise ModeError(f"TS refused: {reason}")
            if button == "TIC":
                try:
                    validate_initial(req.get("values"), self.scenario.earth, section="tic")
                except ScenarioError as exc:
                    raise ModeError(*str(exc).splitlines()) from None
            if "hold_s" in req and button != "HOLD":
                raise ModeError(f"{button}: hold_s goes with HOLD only")
            return new
        if mode in (Mode.END,):
            raise ModeError(f"{kind} refused: the run has ended: press IC to start again")
        if self.machine.kind != "hybrid":
            raise ModeError(f"{kind} refused: the 3dof model has no analog section (no pilot, no TRFCS)")
        if kind == "input":
            name, value = req.get("name"), req.get("value")
            if name not in PILOT_INPUTS:
                raise ModeError(f"input {name!r}: not a pilot input (one of {', '.join(PILOT_INPUTS)})")
            _, _, lo, hi = PILOT_INPUTS[name]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ModeError(f"input {name}: must be a finite number (got {value!r})")
            if not lo <= value <= hi:
                raise ModeError(f"input {name}: must be within {lo:g}..{hi:g} (got {value:g})")
            return mode
        if kind == "control":
            if req.get("value") not in CONTROL_MODES:
                raise ModeError(f"control: must be one of {', '.join(CONTROL_MODES)} (got {req.get('value')!r})")
            return mode
        if kind == "failure":
            failure = req.get("failure")
            if failure not in FAILURES:
                raise ModeError(f"failure {failure!r}: not a failure (one of {', '.join(FAILURES)})")
            jet = req.get("jet")
            if failure in JET_FAILURES and not req.get("clear"):
                if isinstance(jet, bool) or not isinstance(jet, int) or not 1 <= jet <= 6:
                    raise ModeError(f"failure {failure}: jet must be a jet number 1..6 (got {jet!r})")
            elif jet is not None and failure not in JET_FAILURES:
                raise ModeError(f"failure {failure}: takes no jet number")
            return mode
        raise ModeError(f"{kind!r}: not an input (button, input, control, failure)")

    def _flush_queue(self, once_per_input: bool = False):
        """Apply the queued requests. ``once_per_input`` (at a frame boundary in OP): a value for
        an input already applied at this boundary waits for the next one, so the journal holds one
        entry per input per frame even when the pacer services one boundary twice (a slice that
        ends on it, then a new input, then the next slice)."""
        queue, self._queue = self._queue, []
        flight = len(self.flight_starts)
        for req in queue:
            key = _coalesce_key(req)
            if once_per_input and key is not None and self._applied_at.get(key) == (flight, self.tick):
                self._queue.append(req)
                continue
            self._apply(req)
            if key is not None:
                self._applied_at[key] = (flight, self.tick)

    def _apply(self, req):
        kind = req["kind"]
        before = self.mode
        # journaled where it was applied: IC and TIC rebuild the machine (tick 0), and a replay
        # must meet the entry where the original met it, before applying it
        where = (self.frame, self.tick, self.t_s)
        record = {"type": kind, **{k: v for k, v in req.items() if k != "kind"}}
        typed = None
        if kind == "button":
            typed = self._apply_button(req)
            record["mode_before"], record["mode_after"] = before.name, self.mode.name
            if req["button"] == "TS":
                record["dlt_s"], record["time_scale"] = self.dlt_s, self.time_scale
        elif kind == "input":
            index, scale, _, _ = PILOT_INPUTS[req["name"]]
            self.machine.inp[index] = float(req["value"]) * scale
        elif kind == "control":
            self.machine.inp[Y.I_CONTROL_MODE] = Y.CONTROL_MODES[req["value"]]
        elif kind == "failure":
            self._apply_failure(req, record)
        if not (kind == "button" and req["button"] == "DUMP"):  # the DUMP journals itself, with its hash
            self._journal(record, at=(before if kind == "button" else None), where=where)
        return typed

    def _apply_failure(self, req, record):
        inp, failure, clear = self.machine.inp, req["failure"], req.get("clear", False)
        if failure in ("guidance_frozen", "guidance_wild"):
            if clear:
                inp[Y.I_GUIDANCE_FAIL] = Y.GUIDANCE_OK
            else:
                inp[Y.I_GUIDANCE_FAIL] = Y.GUIDANCE_FROZEN if failure == "guidance_frozen" else Y.GUIDANCE_WILD
                if failure == "guidance_frozen":  # the errors the guidance froze at: the present words
                    inp[Y.I_FROZEN_DR_FT] = self.machine.words[Y.W_DR_ERR_FT]
                    inp[Y.I_FROZEN_CR_FT] = self.machine.words[Y.W_CR_ERR_FT]
                    record["frozen_dr_ft"], record["frozen_cr_ft"] = float(inp[Y.I_FROZEN_DR_FT]), float(inp[Y.I_FROZEN_CR_FT])
        elif failure == "nose_sensor":
            inp[Y.I_SENSOR_FAIL] = 0.0 if clear else 1.0
        elif failure == "jet_stuck_on":
            inp[Y.I_JET_STUCK_ON] = 0.0 if clear else float(req["jet"])
        elif failure == "jet_failed_off":
            inp[Y.I_JET_FAILED_OFF] = 0.0 if clear else float(req["jet"])
        elif failure == "elevator_stuck":
            inp[Y.I_ELEVATOR_STUCK] = 0.0 if clear else 1.0

    def _apply_button(self, req):
        button = req["button"]
        new_mode = next_mode(self.mode, button)
        if button == "IC":
            self._build()
            return None
        if button == "TIC":
            values = dict(req["values"])
            ic = validate_initial(values, self.scenario.earth, section="tic")
            source = dict(self.scenario.source)
            source["initial"] = values
            self.scenario = replace(self.scenario, initial=ic, source=source)
            self._build()
            return None
        if button == "TYTI":
            lines = printout.tyti_listing(self.scenario, self.dlt_s, self.time_scale)
            self.listing += lines
            return lines
        if button == "TRA":
            self.machine.transfer_set()
            self.transfers += 1
        elif button == "DA_TEST":
            self.da_presses += 1
        elif button == "TS":
            self.time_scale = 1 if self.time_scale == 20 else 20
            self.machine.set_frame_ticks(ticks_from_seconds(dlt_for_time_scale(self.time_scale)))
        elif button == "DUMP":
            self.mode = new_mode
            return self._dump(periodic=False)
        if button == "HOLD" and req.get("hold_s"):
            self.held_s += float(req["hold_s"])
        self.mode = new_mode
        return None

    # -- the print-out ------------------------------------------------------------------------
    def _dump(self, periodic: bool):
        row = self.snapshot()
        lines = printout.dump_listing(row, self.frame, self.tick, self.mode.name, periodic)
        self.listing += lines
        digest, each = self.state_hash()
        record = {"type": "dump", "periodic": periodic, "state_sha256": digest, "arrays": each,
                  "values": {name: float(row[i]) for i, name in enumerate(C.CHANNEL_NAMES) if name != "mode"},
                  "inputs": {name: float(self.machine.inp[i]) for name, i in INPUT_NAMES.items()}}
        self._journal(record, flush=True)
        self.dumps.append(record)
        self.dump_count += 1
        if self.on_dump is not None:
            self.on_dump(record)
        return lines

    # -- the journal --------------------------------------------------------------------------
    def _journal(self, record, at=None, flush=False, where=None):
        frame, tick, t_s = (self.frame, self.tick, self.t_s) if where is None else where
        entry = {**record, "frame": frame, "tick": tick, "t_s": t_s,
                 "mode": (at or self.mode).name, "wall_s": round(time.perf_counter() - self._wall0, 6)}
        self.entries.append(entry)
        self.journal_count += 1
        if self.recorder is not None:
            self.recorder.entry(entry, flush=flush)
        return entry

    # -- operation ----------------------------------------------------------------------------
    def service_boundary(self):
        """What the executive does at a frame boundary before the frame: the queued inputs, then
        the periodic DUMP when T >= TT (TT += TP). No-op between boundaries or out of OP."""
        if self.mode != Mode.OP or not self.at_boundary():
            return
        self._flush_queue(once_per_input=True)
        if self.mode == Mode.OP and self._next_dump_tick is not None and self.tick >= self._next_dump_tick:
            self._dump(periodic=True)
            while self._next_dump_tick <= self.tick:
                self._next_dump_tick += self._tp_ticks
        if self.mode == Mode.OP and self.keyframes is not None:
            self.keyframes.maybe_take(self)

    def advance(self, to_tick: int, service_arrival: bool = True) -> int:
        """Operate toward ``to_tick``: only in OP (in any other mode nothing integrates and time
        does not advance). Stops at frame boundaries to apply queued inputs and periodic DUMPs
        (the boundary it arrives at included, unless ``service_arrival`` is False: a replay
        arrives at the boundary of its next journal entry and services it in the journal's
        order, the inputs applied there before the DUMP typed there), at a stop condition or at
        T > TF (mode END). Returns the number of rows recorded."""
        recorded = 0
        m = self.machine
        while self.mode == Mode.OP:
            if self.at_boundary() and (service_arrival or m.tick < to_tick):
                self.service_boundary()
                if self.mode != Mode.OP:
                    break
            if m.tick >= to_tick:
                break
            stop = min(to_tick, m.final_tick)
            if self._next_dump_tick is not None:
                stop = min(stop, self.boundary_at_or_after(self._next_dump_tick))
            if self.keyframes is not None:
                stop = min(stop, self.boundary_at_or_after(self.keyframes.due_tick(self)))
            if self._queue:
                stop = min(stop, m.next_boundary())
            stop = max(stop, m.tick + 1)
            while True:
                n_rows = min(_MAX_CHUNK_ROWS, (stop - m.tick) // max(1, m.frame_ticks) + 2)
                rows = np.zeros((n_rows, C.N_CHANNELS))
                n, reason = m.operate(stop, rows)
                if n:
                    self._chunks.append(rows[:n])
                    self.rows_recorded += n
                    recorded += n
                if reason != EndReason.BUFFER_FULL:
                    break
            if reason in (EndReason.GROUND, EndReason.VELOCITY, EndReason.NONFINITE):
                self._end(reason)
            elif m.finished():
                self._end(EndReason.TF)
        return recorded

    def advance_until(self, tick: int, service_arrival: bool = True) -> int:
        """Operate to the first frame boundary at or after ``tick`` (or the end)."""
        recorded = 0
        while self.mode == Mode.OP:
            target = self.boundary_at_or_after(tick)
            if self.machine.tick >= target:
                break
            recorded += self.advance(target, service_arrival)
        return recorded

    def run_to_end(self) -> int:
        """Operate until T > TF or a stop condition (only from OP)."""
        recorded = 0
        while self.mode == Mode.OP:
            recorded += self.advance(self.machine.final_tick)
        return recorded

    def _end(self, reason: EndReason):
        self.mode = self._pending_mode = Mode.END
        self.end_reason = reason
        self._queue.clear()
        rows = self.telemetry()
        if len(rows):
            rows[-1, C.CH_MODE] = float(Mode.HOLD if reason == EndReason.NONFINITE else Mode.END)
            self.listing += printout.results_listing(rows[-1], self.frame, self.tick,
                                                     END_REASON_NAMES.get(reason, reason.name.lower()), peaks_of(rows))
        digest, each = self.state_hash()
        self._journal({"type": "end", "reason": END_REASON_NAMES.get(reason, reason.name.lower()),
                       "rows": self.rows_recorded, "state_sha256": digest, "arrays": each}, flush=True)


__all__ = ["BUTTONS", "Executive", "ModeError", "FAILURES", "PILOT_INPUTS", "build_machine", "hash_arrays"]
