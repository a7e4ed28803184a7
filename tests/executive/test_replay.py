"""The flight recorder and replay, as a user runs them:

    python run_sim.py batch SCENARIO --out RUN   ->  RUN/journal.jsonl, telemetry.parquet,
                                                     telemetry.csv, dump.txt, summary.json
    python run_sim.py replay RUN/journal.jsonl --out DIR

A replay of a batch run reproduces its telemetry byte for byte; a perturbed journal is caught
at the first DUMP (or the end) with the frame and channels named; a run killed with SIGKILL
leaves a journal that replays up to its last line."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from sim_core.recorder import read_journal
from tests.executive.common import doc, nominal_doc, to_toml

ROOT = Path(__file__).resolve().parents[2]
RUN_SIM = ROOT / "run_sim.py"

EVENTS = [
    {"t_s": 3.0, "button": "HOLD"}, {"t_s": 3.0, "button": "DUMP"}, {"t_s": 3.0, "button": "OP"},
    {"t_s": 6.0, "button": "TS"}, {"t_s": 8.0, "button": "TS"},
    {"t_s": 10.0, "control": "manual"}, {"t_s": 10.0, "input": "tdot_cmd_R_s", "value": -0.5},
    {"t_s": 11.0, "input": "bank_trim_deg", "value": 5.0},
    {"t_s": 12.0, "failure": "jet_stuck_on", "jet": 2}, {"t_s": 15.0, "failure": "jet_stuck_on", "clear": True},
    {"t_s": 16.0, "failure": "guidance_frozen"}, {"t_s": 18.0, "control": "auto"},
    {"t_s": 21.5, "hold_s": 12.0}, {"t_s": 22.0, "button": "DUMP"},
]


def cli(*args, timeout=180):
    return subprocess.run([sys.executable, str(RUN_SIM), *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


@pytest.fixture(scope="module")
def batch_run(tmp_path_factory):
    base = tmp_path_factory.mktemp("rec")
    path = base / "flight.toml"
    path.write_text(to_toml(doc(events=EVENTS, tf_s=30.0, dump_interval_s=5.0)))
    run = base / "run"
    proc = cli("batch", path, "--out", run)
    assert proc.returncode == 0, proc.stderr
    return run


def test_batch_writes_the_run_folder(batch_run):
    names = sorted(p.name for p in batch_run.iterdir())
    assert names == ["dump.txt", "journal.jsonl", "summary.json", "telemetry.csv", "telemetry.parquet"]
    header, entries, problem = read_journal(batch_run / "journal.jsonl")
    assert problem is None
    assert header["scenario"]["title"] == "short_hybrid" and header["scenario"]["events"]
    assert header["software"]["version"] and "git_commit" in header["software"]
    assert entries[-1]["type"] == "end"
    kinds = [e["type"] for e in entries]
    assert kinds.count("dump") == 9  # periodic at 0, 5, 10, 15, 20, 25, 30 s; pressed at 3 s (HOLD) and 22 s (OP)
    assert {"button", "input", "control", "failure", "dump", "end"} <= set(kinds)
    for e in entries:
        assert {"frame", "tick", "t_s", "mode"} <= set(e)
    table = pq.read_table(batch_run / "telemetry.parquet")
    from sim_core import variables as C

    assert table.column_names == list(C.CHANNEL_NAMES)
    assert table.schema.field("h_ft").metadata[b"unit"] == b"ft"
    assert table.num_rows == json.loads((batch_run / "summary.json").read_text())["frames"] + 1
    dump = (batch_run / "dump.txt").read_text()
    assert dump.count("PERIODIC DUMP") == 7 and dump.count("\nDUMP  FRAME") == 2 and "END OF RUN" in dump


def test_replay_reproduces_the_batch_byte_for_byte(batch_run, tmp_path):
    out = tmp_path / "replay"
    t0 = time.perf_counter()
    proc = cli("replay", batch_run / "journal.jsonl", "--out", out)
    wall = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr
    assert "replay complete" in proc.stdout and "9 DUMP state hashes verified" in proc.stdout, proc.stdout
    assert (out / "telemetry.csv").read_bytes() == (batch_run / "telemetry.csv").read_bytes()
    assert pq.read_table(out / "telemetry.parquet").equals(pq.read_table(batch_run / "telemetry.parquet"))
    assert (out / "dump.txt").read_text() == (batch_run / "dump.txt").read_text()
    assert wall < 60


def _perturb(src: Path, dst: Path, change):
    lines = [json.loads(line) for line in src.read_text().splitlines()]
    change(lines)
    dst.write_text("".join(json.dumps(r) + "\n" for r in lines))


def test_perturbed_input_is_caught_with_frame_and_channels(batch_run, tmp_path):
    def change(lines):
        e = next(r for r in lines if r.get("type") == "input" and r["name"] == "tdot_cmd_R_s")
        e["value"] = -0.25
    bad = tmp_path / "journal.jsonl"
    _perturb(batch_run / "journal.jsonl", bad, change)
    proc = cli("replay", bad, "--out", tmp_path / "replay")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    msg = proc.stderr
    # the input took effect at frame 10; the first DUMP after it is the periodic one at 15 s
    assert "DUMP at frame" in msg and "t = 15.000 s" in msg, msg
    assert "channels that differ" in msg and "input tdot_cmd_r_s (journal -0.5, replay -0.25)" in msg, msg


def test_perturbed_scenario_is_caught_at_the_first_dump(batch_run, tmp_path):
    def change(lines):
        lines[0]["scenario"]["initial"]["altitude_ft"] = 400001.0
    bad = tmp_path / "journal.jsonl"
    _perturb(batch_run / "journal.jsonl", bad, change)
    proc = cli("replay", bad, "--out", tmp_path / "replay")
    assert proc.returncode == 1
    assert "frame 0 (tick 0" in proc.stderr and "h_ft (journal 400000.0, replay 400001.0)" in proc.stderr, proc.stderr


def test_perturbed_hash_names_the_state_arrays(batch_run, tmp_path):
    def change(lines):
        d = [r for r in lines if r.get("type") == "dump"][2]
        d["state_sha256"] = "0" * 64
        d["arrays"]["y"] = "0" * 64
    bad = tmp_path / "journal.jsonl"
    _perturb(batch_run / "journal.jsonl", bad, change)
    proc = cli("replay", bad, "--out", tmp_path / "replay")
    assert proc.returncode == 1 and "state arrays that differ: y" in proc.stderr, proc.stderr


def test_killed_run_leaves_a_journal_that_replays(tmp_path):
    d = nominal_doc()
    d["title"] = "killed"
    d["run"]["time_scale"] = 1  # a long run: DLT 0.1 s, a DUMP every 2 s of flight
    d["run"]["dump_interval_s"] = 2.0
    path = tmp_path / "long.toml"
    path.write_text(to_toml(d))
    run = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, str(RUN_SIM), "batch", str(path), "--out", str(run)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    journal_path = run / "journal.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if journal_path.exists() and journal_path.read_text().count("\n") >= 16:
            break
        time.sleep(0.005)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run finished before it could be killed"
    lines = journal_path.read_text().count("\n")
    assert lines >= 16
    assert not (run / "telemetry.csv").exists() and not (run / "summary.json").exists()
    out = tmp_path / "replay"
    rep = cli("replay", journal_path, "--out", out)
    assert rep.returncode == 0, rep.stderr
    assert "replay incomplete" in rep.stdout and "no end record" in rep.stdout, rep.stdout
    _, entries, _ = read_journal(journal_path)
    n_dumps = sum(e["type"] == "dump" for e in entries)
    assert n_dumps >= 10 and f"{n_dumps} DUMP state hashes verified" in rep.stdout, rep.stdout
    assert (out / "telemetry.csv").exists()


def test_a_journal_counting_other_ticks_is_refused(batch_run, tmp_path):
    # a journal of the former 1/2560 s tick (version 1 had no ticks_per_s): its frame and tick
    # numbers mean other instants here, so the replay refuses it before flying anything
    def change(lines):
        del lines[0]["ticks_per_s"]
    bad = tmp_path / "journal.jsonl"
    _perturb(batch_run / "journal.jsonl", bad, change)
    proc = cli("replay", bad, "--out", tmp_path / "replay")
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "ticks of 1/2560 s" in proc.stderr and "1/64000 s" in proc.stderr, proc.stderr
    assert not (tmp_path / "replay").exists()


def test_a_journal_with_an_ic_in_flight_replays(tmp_path):
    # IC rebuilds the machine at tick 0: the journal keeps the entry where it was pressed (the
    # HOLD's tick), so the replay meets it there; the flight after the IC replays to its hashes
    path = tmp_path / "again.toml"
    events = [{"t_s": 4.0, "button": "HOLD"}, {"t_s": 4.0, "button": "DUMP"}, {"t_s": 4.0, "button": "IC"},
              {"t_s": 4.0, "button": "OP"}, {"t_s": 6.0, "button": "DUMP"}]
    path.write_text(to_toml(doc(events=events, tf_s=10.0)))
    run = tmp_path / "run"
    proc = cli("batch", path, "--out", run)
    assert proc.returncode == 0, proc.stderr
    header, entries, _ = read_journal(run / "journal.jsonl")
    ic = next(e for e in entries if e.get("button") == "IC" and e["mode_before"] == "HOLD")
    assert ic["t_s"] == 4.0  # where it was pressed, not the rebuilt machine's 0
    rep = cli("replay", run / "journal.jsonl", "--out", tmp_path / "replayed")
    assert rep.returncode == 0, rep.stdout + rep.stderr
    dumps = [e for e in entries if e["type"] == "dump"]
    assert len(dumps) >= 2 and f"{len(dumps)} DUMP" in rep.stdout, rep.stdout


def test_an_asset_that_only_gained_its_schema_line_is_not_changed(tmp_path):
    """A journal recorded before the shipped files got their ``#:schema`` first line (a TOML
    comment: what the run reads is the same) replays without "asset files changed"; any other
    edit of the file is still reported. A short 3dof flight with the vehicle file a user's copy."""
    import tomllib

    from sim_core.batch import record_batch
    from sim_core.recorder import changed_assets
    from sim_core.replay import replay
    from sim_core.resources import asset_key
    from sim_core.scenario import scenario_from_dict
    from tests.short_scenario import BASE_TOML

    shipped = (ROOT / "assets" / "vehicles" / "trfcs_glider.toml").read_text()
    assert shipped.startswith("#:schema ")
    vehicle = tmp_path / "glider.toml"
    vehicle.write_text(shipped.split("\n", 1)[1])  # as the file was before the directive
    d = tomllib.loads(BASE_TOML)
    d["vehicle"]["file"] = str(vehicle)
    d["run"]["tf_s"] = 20.0
    scenario = scenario_from_dict(d)
    record_batch(scenario, tmp_path / "run")
    header, _, _ = read_journal(tmp_path / "run" / "journal.jsonl")
    key = asset_key(vehicle)
    assert key in header["assets"]

    vehicle.write_text(shipped)  # the directive added
    assert changed_assets(scenario, header["assets"]) == []
    result = replay(tmp_path / "run" / "journal.jsonl")
    assert result.complete and result.problem is None, result.problem

    vehicle.write_text(shipped + "# an edit\n")  # anything else: changed
    assert changed_assets(scenario, header["assets"]) == [key]
    result = replay(tmp_path / "run" / "journal.jsonl")
    assert result.problem == f"asset files changed since the run: {key}"
