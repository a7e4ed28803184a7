"""``python run_sim.py branch RUN_DIR --at T [--events EVENTS.toml] --out DIR`` as a user runs it,
on the short hybrid entry: the branch's telemetry before the fork is the parent's, row for row
and bit for bit; after it the events file's manual bank trim turns the vehicle, and its journal names the
parent and replays alone. Bad input exits 2 with one error line and writes nothing."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from sim_core.cli import main
from sim_core.replay import replay
from sim_core.studies.debrief import compare_branches
from sim_core.studies.report import report_dir

from sim_core.batch import record_batch
from sim_core.scenario import scenario_from_dict
from tests.executive.common import doc

ROOT = Path(__file__).resolve().parents[1]


def _cli(*args):
    return subprocess.run([sys.executable, str(ROOT / "run_sim.py"), *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=180)


def _rows(path):
    with open(path) as f:
        reader = csv.reader(f)
        head = next(reader)
        rows = [r for r in reader]
    i_mode = head.index("mode")
    data = np.array([[float(v) if j != i_mode else 0.0 for j, v in enumerate(r)] for r in rows])
    return head, data


def test_branch_verb(tmp_path, capsys):
    parent = tmp_path / "parent"
    record_batch(scenario_from_dict(doc(dump_interval_s=2.0)), parent)  # the parent (in this process: cheaper)
    events = tmp_path / "what_if.toml"
    events.write_text('[[events]]\nt_s = 9.0\ncontrol = "manual"\n\n'
                      '[[events]]\nt_s = 9.0\ninput = "bank_trim_deg"\nvalue = 30.0\n')
    parent_journal = (parent / "journal.jsonl").read_bytes()

    out = _cli("branch", parent, "--at", 8.0, "--events", events, "--out", tmp_path / "what_if")
    assert out.returncode == 0, out.stderr
    assert "branch of parent at t = 8 s" in out.stdout
    head, p = _rows(parent / "telemetry.csv")
    _, b = _rows(tmp_path / "what_if" / "telemetry.csv")
    t, bank = head.index("t_s"), head.index("bank_deg")
    before = p[:, t] < 8.0
    assert before.sum() == 8 and np.array_equal(b[:8], p[:8])  # identical before the fork
    after = p[:, t] >= 12.0
    # in manual the trim is the bank command's 30 deg from t = 9 s; the vehicle rolls toward it at
    # the jets' pace (about 1.5 deg/s up there), the parent's bank stays at 0: the difference has
    # the trim's sign, grows every frame and is past 1 deg from 12 s on
    diff = b[after, bank] - p[after, bank]
    assert np.all(diff > 1.0) and np.all(np.diff(diff) > 0.0), diff
    assert np.all(np.abs(p[after, bank]) < 1e-6)
    lines = [json.loads(x) for x in (tmp_path / "what_if" / "journal.jsonl").read_text().splitlines()]
    assert lines[0]["branch"]["parent"] == "parent" and lines[0]["branch"]["fork_t_s"] == 8.0
    trim = [e for e in lines if e["type"] == "input" and e["name"] == "bank_trim_deg"]
    assert len(trim) == 1 and trim[0]["t_s"] == 9.0
    summary = json.loads((tmp_path / "what_if" / "summary.json").read_text())
    assert summary["branch"]["parent"] == "parent"
    r = replay(tmp_path / "what_if" / "journal.jsonl")
    assert r.complete and r.dumps_verified == summary["dumps"], r
    assert (parent / "journal.jsonl").read_bytes() == parent_journal

    # the report compares the two branches (table, overlaid time histories)
    (tmp_path / "somewhere_else").mkdir()
    md = report_dir(parent, tmp_path / "report").read_text()
    assert "## Branches" in md and "| what_if | parent @ 8 s |" in md and (tmp_path / "report" / "branches.png").is_file()
    rows = {r["run"]: r for r in compare_branches(tmp_path / "what_if")["branches"]}
    assert set(rows) == {"parent", "what_if", "somewhere_else"} - {"somewhere_else"}
    assert rows["parent"]["pilot_inputs"] == [] and [p["name"] for p in rows["what_if"]["pilot_inputs"]] == \
        ["control", "bank_trim_deg"]
    for r in rows.values():  # the score is its stated formula
        past = sum(r["time_past_limit_s"].values())
        used = r["propellant"]["used_slug"] / r["propellant"]["start_slug"]
        assert r["score"] == r["miss"]["miss_nm"] + 0.1 * past + 10.0 * used
        assert r["peaks"]["Ts_R"]["value"] == max(_rows(tmp_path / r["run"] / "telemetry.csv")[1][:, head.index("Ts_R")])

    # bad input: one error line, exit 2, nothing written (the CLI's main, in this process: cheaper)
    early = tmp_path / "early.toml"
    early.write_text('[[events]]\nt_s = 3.0\ncontrol = "manual"\n')
    for args, words in ((("--at", 80.0), "outside the flown span"), (("--at", 8.0, "--events", early), "before the fork"),
                        (("--at", 8.0, "--events", tmp_path / "none.toml"), "no file")):
        code = main(["branch", str(parent), *map(str, args), "--out", str(tmp_path / "bad")])
        err = capsys.readouterr().err
        assert code == 2 and words in err and err.count("error:") == 1, err
        assert not (tmp_path / "bad").exists()
