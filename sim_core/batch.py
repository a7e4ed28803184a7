"""Headless batch runs: fly a scenario as fast as possible through the executive (its events
included), then write the run folder (record_batch: sim_core.recorder) or just telemetry.csv and
summary.json (write_outputs, for the sweeps). The same runner serves tests, studies and replay."""

from __future__ import annotations

import json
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
from sim_core.dos.modes import EndReason, Mode
from sim_core.events import apply_event, describe_event, play_events  # noqa: F401 (public here too)
from sim_core.prepare import digital_setup
from sim_core.scenario import Scenario
from sim_core.telemetry import mode_name, peaks_of, summarize, write_telemetry_csv  # noqa: F401 (public here too)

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


def run_batch(scenario: Scenario, recorder=None, on_refused=None) -> BatchResult:
    """Fly a scenario as fast as possible through the executive: IC, TYTI, OP at t = 0, the
    scenario's [[events]] at the first frame boundary at or after their t_s, then on to T > TF or
    a stop. A refused event is reported to ``on_refused(event, ModeError)`` (and journaled) and
    the run goes on, as an operator's refused press would."""
    from sim_core.executive import Executive

    ex = Executive(scenario, recorder)
    wall0 = time.perf_counter()
    ex.press("TYTI")
    ex.press("OP")
    refused = play_events(ex, scenario.events, on_refused)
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

