"""The bounds of cockpit/limits.py, cockpit/origins.py and the core's command queue, piece by
piece (no server: fake clocks and a fake core), and the executive's own coalescing of queued
inputs (one journal entry per input per frame)."""

from __future__ import annotations

import asyncio
import json
import threading
import time

import pytest

from cockpit.limits import InputCoalescer, RateLimit
from cockpit.origins import Origins, normalize_origin, split_host
from cockpit.pacing import COMMAND_QUEUE_MAX, CoreBusy, LatestSlot, Pacer
from cockpit.server import resolve_token
from sim_core.executive import Executive
from tests.cockpit.helpers import run
from tests.executive.common import scenario


class FakeClock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def test_rate_limit_bucket_and_reports():
    clock = FakeClock()
    lim = RateLimit(rate_per_s=100, burst=50, clock=clock)
    assert sum(lim.allow() for _ in range(80)) == 50  # the burst, then nothing more at this instant
    assert lim.dropped == 30
    assert lim.report_due() == 30 and lim.report_due() == 0  # at most one report a second
    clock.t += 0.25  # 25 tokens back
    assert sum(lim.allow() for _ in range(40)) == 25
    clock.t += 0.5
    assert lim.report_due() == 0  # 0.75 s since the last report
    clock.t += 0.3
    assert lim.report_due() == 15
    clock.t += 100.0  # refills to the burst, never beyond
    assert sum(lim.allow() for _ in range(200)) == 50
    assert RateLimit(rate_per_s=0).allow()  # 0: no limit


def test_rate_limit_calls_a_sustained_flood_a_flood():
    clock = FakeClock()
    busy = RateLimit(rate_per_s=100, burst=100, clock=clock)
    for _ in range(20):  # 3x the limit for 2 s: over the limit, not a flood
        for _ in range(30):
            busy.allow()
        clock.t += 0.1
        busy.report_due()
        assert not busy.flood
    flood = RateLimit(rate_per_s=100, burst=100, clock=clock)
    verdicts = []
    for _ in range(25):  # 20x the limit for 2.5 s
        for _ in range(200):
            if not flood.allow():
                flood.report_due()
        clock.t += 0.1
        verdicts.append(flood.flood)
    assert not verdicts[0] and verdicts[-1]  # not at the first drop; after a whole second of it


def test_coalescer_keeps_the_newest_value_per_input_and_answers_everyone():
    applied, replies = [], []

    async def apply(items):
        applied.append(list(items))
        await asyncio.sleep(0.01)
        return [(True, {"queued": True})] * len(items)

    async def go():
        co = InputCoalescer(apply, lambda c, mid, kind, ok, r: replies.append((c, mid, kind, ok, r)), lambda: 0.05)
        co.start()
        co.put("slider", "tdot_cmd", 0.0, "pilot", 0)
        await asyncio.sleep(0.005)  # the idle task takes it at once
        for i in range(1, 500):  # then a burst much faster than the flush period
            co.put("slider", "tdot_cmd", float(i), "pilot", i)
            co.put("slider", "bank_trim", -float(i), "pilot", 1000 + i)
        co.put("control", "mode", "manual", "pilot", "c1")
        await asyncio.sleep(0.3)
        await co.stop()
        return co

    co = run(go())
    flat = [item for batch in applied for item in batch]
    # the first put is flushed at once (the task was idle); the rest wait for the next flush
    assert len(applied) == 2, applied
    assert applied[0] == [("slider", "tdot_cmd", 0.0)]
    assert applied[-1] == [("slider", "tdot_cmd", 499.0), ("slider", "bank_trim", -499.0), ("control", "mode", "manual")]
    assert len(flat) <= 2 * 3
    assert len(replies) == 1000  # every message answered exactly once
    assert sorted(r[1] for r in replies if r[1] != "c1") == list(range(500)) + list(range(1001, 1500))
    superseded = [r for r in replies if r[4].get("superseded")]
    assert len(superseded) == co.superseded == 1000 - len(flat)


def test_coalescer_reports_a_core_that_fails():
    replies = []

    async def apply(items):
        raise TimeoutError("core")

    async def go():
        co = InputCoalescer(apply, lambda c, mid, kind, ok, r: replies.append((mid, ok, r)), lambda: 0.05)
        co.start()
        co.put("slider", "tdot_cmd", 1.0, None, 7)
        await asyncio.sleep(0.1)
        await co.stop()

    run(go())
    assert len(replies) == 1 and replies[0][0] == 7 and replies[0][1] is False
    assert isinstance(replies[0][2], TimeoutError)


def test_core_command_queue_is_bounded():
    pacer = Pacer(driver=None, slot=LatestSlot())  # not started: nothing drains the queue
    futures = [pacer.call(lambda: None) for _ in range(COMMAND_QUEUE_MAX)]
    assert all(not f.done() for f in futures)
    over = pacer.call(lambda: None)
    assert over.done() and isinstance(over.exception(), CoreBusy)
    assert pacer.commands.qsize() == COMMAND_QUEUE_MAX


def test_executive_applies_only_the_newest_queued_value_per_input():
    ex = Executive(scenario())
    ex.press("OP")
    ex.advance(ex.tick + 640)  # between two frame boundaries (1 s frames at 20x)
    assert not ex.at_boundary()
    for v in (1.0, 2.0, 3.0):
        ex.set_input("tdot_cmd_R_s", v)
        ex.set_input("bank_trim_deg", -v)
    ex.set_control("manual")
    ex.set_control("auto")
    ex.set_input("tdot_cmd_R_s", 4.0)
    before = len(ex.entries)
    assert ex.status()["queued"] == 3
    ex.advance(ex.boundary_at_or_after(ex.tick) + 64)
    new = [e for e in ex.entries[before:] if e["type"] in ("input", "control")]
    assert [(e["type"], e.get("name"), e["value"]) for e in new] == [
        ("input", "bank_trim_deg", -3.0), ("control", None, "auto"), ("input", "tdot_cmd_R_s", 4.0)]
    assert len({e["frame"] for e in new}) == 1


def test_live_executive_keeps_no_journal_in_memory(tmp_path):
    from sim_core.recorder import Recorder

    sc = scenario()
    ex = Executive(sc, Recorder(tmp_path / "run", sc), keep_journal=False)
    ex.press("OP")
    for k in range(200):
        ex.set_input("bank_trim_deg", float(k % 90))
        ex.advance(ex.tick + 640)
    ex.press("HOLD")
    ex.advance(ex.boundary_at_or_after(ex.tick))
    ex.press("DUMP")
    ex.press("DUMP")
    assert len(ex.entries) == 1 and ex.entries[-1]["type"] == "dump"  # only the last one
    assert len(ex.dumps) == 1 and ex.dump_count >= 2  # counted, not kept
    ex.recorder.close()
    lines = [json.loads(ln) for ln in (tmp_path / "run" / "journal.jsonl").read_text().splitlines()[1:]]
    inputs = [e for e in lines if e["type"] == "input"]
    # the journal is the file: 200 inputs over 2 s of 1 s frames, one per frame boundary
    assert len(inputs) >= 2 and len({e["frame"] for e in inputs}) == len(inputs)


def test_origin_rules():
    lan = Origins("0.0.0.0", 8000, ["https://sim.example"])
    assert lan.origin_allowed(None, "127.0.0.2:8000")  # no Origin: not a browser
    assert lan.origin_allowed("http://127.0.0.2:8000", "127.0.0.2:8000")
    assert lan.origin_allowed("http://192.0.2.7:8000", "192.0.2.7:8000")
    assert lan.origin_allowed("http://[fd00::2]:8000", "[fd00::2]:8000")
    assert lan.origin_allowed("http://localhost:8000", "127.0.0.1:8000")  # the server's own loopback aliases
    assert lan.origin_allowed("https://sim.example", "sim.example")
    assert lan.origin_allowed("https://SIM.example:443/", "whatever")  # listed: any Host
    for bad in ("http://evil.example:8000", "http://127.0.0.2:8001", "http://127.0.0.3:8000", "null", "",
                "ftp://127.0.0.2:8000", "http://127.0.0.2", "https://sim.example:8443", "http://sim.example"):
        assert not lan.origin_allowed(bad, "127.0.0.2:8000"), bad
    # a rebound name: Origin and Host agree, so it is the Host check that refuses it
    assert lan.origin_allowed("http://evil.example:8000", "evil.example:8000")
    assert lan.host_allowed("127.0.0.2:8000") and lan.host_allowed("[fd00::2]:8000") and lan.host_allowed("sim.example")
    assert not lan.host_allowed("evil.example:8000") and not lan.host_allowed("")
    local = Origins("127.0.0.1", 8000)
    assert local.host_allowed("localhost:8000") and not local.host_allowed("127.0.0.2:8000")
    assert split_host("[::1]:80") == ("::1", 80) and split_host("Name") == ("name", None)
    assert normalize_origin("http://h") == ("http", "h", 80) and normalize_origin("h:80") is None
    with pytest.raises(ValueError, match="allowed-origin"):
        Origins("0.0.0.0", 8000, ["sim.example"])


def test_token_sources(tmp_path):
    f = tmp_path / "token"
    f.write_text("  from-file  \nsecond line\n")
    env = {"TRFCS_TOKEN": "from-env"}
    assert resolve_token("flag", None, env) == "flag"
    assert resolve_token(None, str(f), env) == "from-file"
    assert resolve_token(None, None, env) == "from-env"
    assert resolve_token(None, None, {}) is None  # generated by ServerConfig
    for args, message in ((("a", str(f)), "give one"), ((None, str(tmp_path / "none")), "token-file"),
                          ((None, None), "empty")):
        with pytest.raises(ValueError, match=message):
            resolve_token(*args, {"TRFCS_TOKEN": "  "})
    (tmp_path / "empty").write_text("\n")
    with pytest.raises(ValueError, match="empty"):
        resolve_token(None, str(tmp_path / "empty"), {})


def test_a_stop_that_cannot_join_leaves_the_close_to_the_core_thread(tmp_path, caplog):
    from cockpit.session import Core

    core = Core(runs_dir=tmp_path, scenario=scenario())
    core.start()
    core.call(lambda: core.cmd_button("OP")).result(10)
    time.sleep(0.5)  # a few frames flown: closing writes the run's files
    release = threading.Event()
    core.call(lambda: release.wait(10))  # a long command in the core thread (as a long seek is)
    time.sleep(0.2)
    with caplog.at_level("ERROR", logger="cockpit.session"):
        assert core.stop(timeout=0.3) is False  # reported ...
    assert "did not stop" in caplog.text
    assert not core.live.closed  # ... and the session not closed from this thread
    release.set()
    core.pacer._thread.join(10)
    assert core.live.closed  # the core thread closed it when its step ended
    run_dir = core.live.run_dir
    assert (run_dir / "journal.jsonl").is_file() and (run_dir / "summary.json").is_file()


def test_fault_never_raises_even_when_its_report_fails():
    from cockpit.session import _Driver

    events = []
    d = _Driver(Executive(scenario()), lambda kind, payload: events.append(kind))
    d.ex.press("OP")
    d.advance(d.next_target(640))

    def broken():
        raise RuntimeError("print-out failed")

    d.after_slice = broken
    d.fault("test fault")  # must not raise
    assert d.fault_message == "test fault" and d.ex.mode.name == "HOLD" and "fault" in events
