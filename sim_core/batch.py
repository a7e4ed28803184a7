"""Headless batch runs: fly a scenario as fast as possible through the executive (its events
included), then write the run folder (record_batch: sim_core.recorder) or just telemetry.csv and
summary.json (write_outputs, for the sweeps). The same runner serves tests, studies and replay."""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim_core import variables as C
from sim_core.digital import state as S
from sim_core.digital.flight import ALPHA_HELD, fly_digital, report_frame
from sim_core.dos.modes import END_REASON_NAMES, EndReason, Mode
from sim_core.prepare import digital_setup
from sim_core.scenario import Scenario

_CHUNK_ROWS = 4096


@dataclass
class BatchResult:
    scenario: Scenario
    rows: np.ndarray  # (n_frames + 1, N_CHANNELS)
    summary: dict

    @property
    def telemetry(self) -> dict:
        return {name: self.rows[:, i] for i, name in enumerate(C.CHANNEL_NAMES)}


def fly_3dof(scenario: Scenario):
    """Digital-only flight with the attitude of [initial] held. Returns (rows, reason, wall_s)."""
    setup = digital_setup(scenario)
    x, u, p = setup.state, setup.inputs, setup.params
    tables = setup.flight_tables()
    work = np.zeros((6, S.N_STATE))
    aux = np.zeros(S.N_AUX)
    chunks = []
    rows = np.zeros((_CHUNK_ROWS, C.N_CHANNELS))
    report_frame(rows[0], x, u, p, 0, float(Mode.OP), *tables, work[5], aux)
    first = 1
    tick = 0
    wall0 = time.perf_counter()
    while True:
        n, reason, tick = fly_digital(x, u, p, tick, scenario.frame_ticks, scenario.end_tick,
                                      scenario.stop_altitude_ft, scenario.stop_velocity_fps,
                                      *tables, rows, first, work, aux, ALPHA_HELD, ALPHA_HELD)
        chunks.append(rows[:n].copy())
        if reason != EndReason.BUFFER_FULL:
            break
        first = 0
    wall_s = time.perf_counter() - wall0
    return np.concatenate(chunks), EndReason(reason), wall_s


def describe_event(event) -> str:
    """One scenario event in a few words (the teletype's and the journal's reader's)."""
    kind = event["kind"]
    if kind == "button":
        return f"HOLD {event['hold_s']:g} s" if "hold_s" in event else event["button"]
    if kind == "input":
        return f"{event['name']} = {event['value']:g}"
    if kind == "failure":
        jet = f" jet {event['jet']}" if event.get("jet") is not None else ""
        return f"{event['failure']}{jet}{' cleared' if event.get('clear') else ''}"
    if kind == "control":
        return f"control {event['value']}"
    return kind


def apply_event(executive, event):
    """One scenario event on the executive (raises ModeError when it is refused)."""
    kind = event["kind"]
    if kind == "button":
        if "hold_s" in event:
            executive.press("HOLD", hold_s=event["hold_s"])
            executive.press("OP")  # time stands still in HOLD: the hold ends at the same tick
        else:
            executive.press(event["button"])
    elif kind == "input":
        executive.set_input(event["name"], event["value"])
    elif kind == "failure":
        executive.set_failure(event["failure"], jet=event.get("jet"), clear=event.get("clear", False))
    elif kind == "control":
        executive.set_control(event["value"])
    else:
        raise ValueError(f"event {event!r}: unknown kind")


def run_batch(scenario: Scenario, recorder=None, on_refused=None) -> BatchResult:
    """Fly a scenario as fast as possible through the executive: IC, TYTI, OP at t = 0, the
    scenario's [[events]] at the first frame boundary at or after their t_s, then on to T > TF or
    a stop. A refused event is reported to ``on_refused(event, ModeError)`` (and journaled) and
    the run goes on, as an operator's refused press would."""
    from sim_core.dos.mode_control import ModeError
    from sim_core.dos.timing import TICKS_PER_S
    from sim_core.executive import Executive

    ex = Executive(scenario, recorder)
    wall0 = time.perf_counter()
    ex.press("TYTI")
    ex.press("OP")
    refused = []
    for event in scenario.events:
        if ex.mode == Mode.END:
            break
        if ex.mode == Mode.OP:
            ex.advance_until(math.ceil(event["t_s"] * TICKS_PER_S - 1e-6))
        if ex.mode == Mode.END:
            break
        try:
            apply_event(ex, event)
        except ModeError as exc:
            refused.append({"event": event["index"], "t_s": event["t_s"], "reasons": exc.messages})
            if on_refused is not None:
                on_refused(event, exc)
    ex.run_to_end()
    wall_s = time.perf_counter() - wall0
    rows = ex.telemetry()
    reason = ex.end_reason if ex.mode == Mode.END else EndReason.RUNNING
    summary = summarize(scenario, rows, reason, wall_s, model=scenario.model)
    summary["dlt_s_end"] = ex.dlt_s
    summary["events"] = {"given": len(scenario.events), "refused": refused}
    summary["dumps"] = ex.dump_count
    summary["held_s"] = ex.held_s
    summary["final_state_sha256"] = ex.state_hash()[0]
    result = BatchResult(scenario, rows, summary)
    result.executive = ex
    return result


def record_batch(scenario: Scenario, out_dir, on_refused=None) -> BatchResult:
    """A batch run that writes its run folder (sim_core.recorder): journal.jsonl as it happens,
    then telemetry.parquet, telemetry.csv, dump.txt and summary.json."""
    from sim_core.recorder import Recorder

    recorder = Recorder(out_dir, scenario)
    try:
        result = run_batch(scenario, recorder=recorder, on_refused=on_refused)
        recorder.finish(result.executive, result.summary)
    finally:
        recorder.close()
    return result


def _peak(rows, channel, absolute=False):
    values = np.abs(rows[:, channel]) if absolute else rows[:, channel]
    finite = np.where(np.isfinite(values), values, -np.inf)
    i = int(np.argmax(finite))
    return {"value": float(rows[i, channel]), "t_s": float(rows[i, C.CH_T_S])}


def peaks_of(rows: np.ndarray) -> dict:
    return {name: _peak(rows, C.CHANNEL_NAMES.index(name)) for name in ("Ts_R", "T_R", "nz_g", "qbar_psf", "qdot_btu_ft2s")}


def summarize(scenario: Scenario, rows: np.ndarray, reason: EndReason, wall_s: float, model: str) -> dict:
    last = rows[-1]
    t_end = float(last[C.CH_T_S])
    earth = scenario.earth.as_dict()
    return {
        "scenario": scenario.name,
        "model": model,
        "end_reason": END_REASON_NAMES.get(reason, reason.name.lower()),
        "end_time_s": t_end,
        "frames": int(rows.shape[0] - 1),
        "dlt_s": scenario.dlt_s,
        "earth": {k: earth[k] for k in ("model", "gm_ft3_s2", "j", "j2", "re_ft", "e2", "omega_rad_s")},
        "peaks": peaks_of(rows),
        "final": {name: float(last[C.CHANNEL_NAMES.index(name)]) for name in (
            "h_ft", "lat_deg", "lon_deg", "v_fps", "gamma_deg", "sigma_deg", "rtg_nm", "crtg_nm",
            "dr_err_nm", "cr_err_nm", "qts_btu_ft2")},
        "wall_time_s": wall_s,
        "times_real_time": t_end / wall_s if wall_s > 0 else float("inf"),
    }


def mode_name(code: float) -> str:
    try:
        return Mode(int(code)).name
    except ValueError:
        return str(code)


def write_telemetry_csv(rows: np.ndarray, path: Path):
    """Channel names (units in the names) as the header; the mode column as its name."""
    with open(path, "w", newline="") as f:
        f.write(",".join(C.CHANNEL_NAMES) + "\n")
        for row in rows:
            cells = [repr(float(v)) for v in row]
            cells[C.CH_MODE] = mode_name(row[C.CH_MODE])
            f.write(",".join(cells) + "\n")


def write_outputs(result: BatchResult, out_dir) -> Path:
    """Write into a temporary folder beside out_dir, then move the files in: a failure or a
    kill leaves either no file or a complete one, never a half-written file under its name."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".partial-", dir=out_dir))
    try:
        write_telemetry_csv(result.rows, tmp / "telemetry.csv")
        (tmp / "summary.json").write_text(json.dumps(result.summary, indent=2) + "\n")
        for name in ("telemetry.csv", "summary.json"):
            os.replace(tmp / name, out_dir / name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out_dir

