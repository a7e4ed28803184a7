"""Faults in clients never reach the simulation; faults in the core put it in HOLD with a DUMP.

A fuzzer throws 10,000 malformed messages (random JSON, wrong types and ranges, unknown fields,
NaN / Infinity, oversize and binary frames) at the server while it holds: each gets an error and
the machine's state hash is unchanged. 500 connect / disconnect cycles during a 20x run cause
no overrun beyond the quiet baseline and no memory growth beyond a stated bound; a client that
stops reading does not slow the others."""

import asyncio
import json
import random
import time

import psutil
import pytest
import websockets

from tests.cockpit.helpers import (TOKEN, Client, ServerProcess, instructor_flying_at_20x,
                                   overruns_within_quiet_bound, pacer_stats, press, run, state_hash, wait_mode)

RSS_BOUND_MB = 25.0  # growth allowed over 450 connect/disconnect cycles (after 50 to warm up)


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """The fuzzer sends its 10,000 messages far faster than a page would: the per-connection
    rate limit is off here (--rate-limit 0) so that every message is parsed and answered; the
    limit itself is tested in test_limits.py."""
    srv = ServerProcess(tmp_path_factory.mktemp("cockpit") / "runs", extra=("--rate-limit", "0"))
    yield srv
    srv.stop()


def _invalid_messages(rng: random.Random, n: int):
    """n messages none of which is a valid command for an instructor without a takeover (a
    valid one would change the state: the test would see an ack and fail)."""
    junk_values = [None, True, False, 0, -1, 1.5, 1e308, -1e308, "", "x" * 300, [], {}, [1, 2], {"a": 1}, "OP",
                   "op", "HOLDX", 2, 21, 1.0, "20"]
    templates = [
        lambda: {"type": "button", "name": rng.choice(["op", "FOO", "", "OP ", "hold", 1, None, ["OP"]])},
        lambda: {"type": "button", "name": "OP", rng.choice(["extra", "value", "token", "Name"]): rng.choice(junk_values)},
        lambda: {"type": "button"},
        lambda: {"type": rng.choice(["Button", "BUTTON", "buttons", "", "op", "hello", "telemetry", "error", "status"]),
                 "name": "OP"},
        lambda: {"type": rng.choice(junk_values), "name": "OP"},
        lambda: {"name": "OP"},
        lambda: {"type": "slider", "name": "tdot_cmd", "value": rng.choice([True, "1", None, [], 51.0, -50.01, 1e9])},
        lambda: {"type": "slider", "name": rng.choice(["tdot", "bank", "", 1, "tdot_cmd_R_s"]), "value": 1.0},
        lambda: {"type": "slider", "name": "bank_trim", "value": rng.uniform(90.001, 1e6) * rng.choice([-1, 1])},
        lambda: {"type": "control", "mode": rng.choice(["fixed", "AUTO", "", None, 1, "manual "])},
        lambda: {"type": "failure", "name": rng.choice(["jet_stuck_on", "jet_failed_off"]),
                 "jet": rng.choice([0, 7, -1, 1.5, "1", True, None, 99])},
        lambda: {"type": "failure", "name": rng.choice(["nose", "", "guidance", 3]), "clear": False},
        lambda: {"type": "failure", "name": "nose_sensor", "jet": 2},
        lambda: {"type": "time_scale", "value": rng.choice([0, 2, 10, 19, 21, "20", 20.5, None, True, -1])},
        lambda: {"type": "tic", "values": rng.choice([[], "x", None, 1, {"altitude_ft": "high"}, {"altitude_ft": True}])},
        lambda: {"type": "tic", "values": {"altitude_ft": rng.uniform(-1e7, -1), "latitude_deg": 0.0}},
        lambda: {"type": "tic", "values": {"altitude_ft": 300000.0, "latitude_deg": 0.0, "longitude_deg": 0.0,
                                           "velocity_fps": 24000.0, "flight_path_deg": -1.0, "heading_deg": 0.0}},
        lambda: {"type": "takeover", "active": rng.choice(["yes", 1, 0, None, []])},
        lambda: {"type": "takeover"},
        lambda: {"type": "scenario", "name": rng.choice(["../secret", "/etc/passwd", "nominal.toml", "no_such_one",
                                                          "", "a/b", "..", "nominal\x00", 5])},
        lambda: {"type": "recordings", "all": True},
        lambda: {"type": "replay", "run": rng.choice(["../x", "..", "/tmp", "nope", "", "a" * 200, 3])},
        lambda: {"type": "replay"},
        lambda: {"type": "replay", "run": "x", "stop": True},
        lambda: {"type": "replay", "stop": True},  # no replay running: refused
        lambda: {"type": "ping", "extra": 1},
        lambda: {"type": "debug", "action": rng.choice(["rm", "", None, "state"])},
        lambda: {"type": "button", "name": "OP", "id": rng.choice([[], {}, 1.5, "x" * 100])},
    ]
    raw = [
        lambda: json.dumps(rng.choice(junk_values)),
        lambda: "".join(rng.choice('{}[]":,0123456789abcnulltrue \\') for _ in range(rng.randint(0, 60))),
        lambda: '{"type": "slider", "name": "tdot_cmd", "value": NaN}',
        lambda: '{"type": "slider", "name": "bank_trim", "value": Infinity}',
        lambda: '{"type": "slider", "name": "bank_trim", "value": -Infinity}',
        lambda: '{"type": "slider", "name": "tdot_cmd", "value": 1e999}',
        lambda: '{"type": "button", "name": "OP"',
        lambda: "[" * 5000 + "]" * 5000,
        lambda: '{"type":"tic","values":{"altitude_ft":NaN}}',
        lambda: "",
        lambda: " ",
        lambda: bytes(rng.randrange(256) for _ in range(rng.randint(0, 64))),
        lambda: json.dumps({"type": "button", "name": "OP"}).encode(),  # a valid command, but binary
    ]
    out = []
    for i in range(n):
        if i % 400 == 7:
            out.append(json.dumps({"type": "button", "name": "OP", "pad": "x" * rng.randint(70_000, 200_000)}))
        elif i % 2500 == 11:
            out.append("x" * 900_000)  # big, but under the 1 MiB frame limit: an error reply, not a close
        elif rng.random() < 0.3:
            out.append(rng.choice(raw)())
        else:
            out.append(json.dumps(rng.choice(templates)(), allow_nan=True))
    return out


def test_fuzz_10000_messages_change_nothing(server):
    async def go():
        c = await Client.connect(server.url("instructor", TOKEN))
        c.keep_telemetry = False
        await press(c, "IC")
        await press(c, "OP")
        await asyncio.sleep(0.5)
        await press(c, "HOLD")
        c.keep_telemetry = True
        await wait_mode(c, "HOLD")
        c.keep_telemetry = False
        before = await state_hash(c)
        obs = await Client.connect(server.url("observer"))
        obs.keep_telemetry = False
        messages = _invalid_messages(random.Random(1965), 10_000)
        errors = 0
        batch = 200
        for k in range(0, len(messages), batch):
            chunk = messages[k:k + batch]
            target = obs if (k // batch) % 10 == 9 else c  # some through an observer
            for m in chunk:
                await target.send(m)
            for _ in chunk:
                r = await target.wait_for(lambda m: m["type"] in ("error", "ack", "pong", "recordings"), timeout=20)
                assert r["type"] == "error", r
                assert isinstance(r["reason"], str) and r["reason"]
                errors += 1
        after = await state_hash(c)
        # still serving: a normal command works on the same connection
        assert (await c.request({"type": "ping"}))["type"] == "pong"
        c.keep_telemetry = True
        m = await c.latest()
        await c.close()
        await obs.close()
        return before, after, errors, m

    before, after, errors, m = run(go())
    assert errors == 10_000
    assert before == after
    assert m["mode"] == "HOLD"


def test_oversize_frame_closes_only_that_connection(server):
    async def go():
        c = await Client.connect(server.url("observer"))
        try:
            await c.send("x" * (2 * 1024 * 1024))
        except websockets.ConnectionClosed:
            pass
        await asyncio.wait_for(c._task, 10)  # the reader ends when the server's close arrives
        # 1009 "message too big", from the server's websocket layer (1 MiB frame limit): not a
        # dropped connection (1006) nor a connection left open (None)
        assert c.ws.close_code == 1009, c.ws.close_code
        d = await Client.connect(server.url("observer"))
        assert (await d.request({"type": "ping"}))["type"] == "pong"
        await d.close()

    run(go())


def test_500_connect_cycles_no_overrun_no_growth(server):
    proc = psutil.Process(server.proc.pid)

    async def cycle(i):
        role = ("observer", "pilot", "instructor")[i % 3]
        c = await Client.connect(server.url(role, TOKEN if role == "instructor" else None))
        if i % 5 == 0:
            await c.latest()
        await c.close()

    stats = pacer_stats

    async def go():
        inst = await instructor_flying_at_20x(server)
        s0 = await stats(inst)
        await asyncio.sleep(4.0)  # the quiet baseline before, same box, same run
        s1 = await stats(inst)
        for i in range(50):
            await cycle(i)
        rss0 = proc.memory_info().rss
        s2 = await stats(inst)
        for i in range(50, 500):
            await cycle(i)
        rss1 = proc.memory_info().rss
        s3 = await stats(inst)
        await asyncio.sleep(4.0)  # and after
        s4 = await stats(inst)
        await press(inst, "HOLD")
        await inst.close()
        return s0, s1, s2, s3, s4, rss0, rss1

    s0, s1, s2, s3, s4, rss0, rss1 = run(go())
    quiet_over = (s1["overruns"] - s0["overruns"]) + (s4["overruns"] - s3["overruns"])
    quiet_slices = (s1["slices"] - s0["slices"]) + (s4["slices"] - s3["slices"])
    during_over, during_slices = s3["overruns"] - s2["overruns"], s3["slices"] - s2["slices"]
    growth_mb = (rss1 - rss0) / 2**20
    print(f"\n450 cycles over {during_slices} slices: {during_over} overruns; quiet (4 s before and after): "
          f"{quiet_over} of {quiet_slices}; RSS growth {growth_mb:.1f} MiB; p99 lateness {s3['p99_ms']:.2f} ms")
    # the overruns during the cycles are charged to them only beyond the quiet rate of the same
    # run (the host's own misses: helpers.overruns_within_quiet_bound)
    assert during_slices > 50  # the run flew while the clients cycled
    assert overruns_within_quiet_bound(during_over, during_slices, quiet_over, quiet_slices), \
        (during_over, during_slices, quiet_over, quiet_slices)
    assert growth_mb < RSS_BOUND_MB


def test_a_client_that_stops_reading_does_not_slow_the_others(server):
    async def go():
        inst = await Client.connect(server.url("instructor", TOKEN))
        await press(inst, "IC")
        assert (await inst.request({"type": "time_scale", "value": 20}))["type"] == "ack"
        await press(inst, "OP")
        # a client that never reads: its socket buffers fill, its sender blocks, nothing else does
        stuck = await websockets.connect(server.url("observer"), max_size=2**22, max_queue=1)
        stuck.transport.pause_reading() if hasattr(stuck, "transport") else None
        others = [await Client.connect(server.url("observer")) for _ in range(3)]
        await asyncio.sleep(0.5)
        for o in others:
            o.telemetry.clear()
        t0 = time.perf_counter()
        await asyncio.sleep(3.0)
        span = time.perf_counter() - t0
        rates = [len(o.telemetry) / span for o in others]
        # receive time - publish time over each client's last 20 frames: the median, so one stall
        # of the shared box does not decide it (a backlog would make every frame late)
        lags = [sorted(max(0.0, t - m["wall_s"]) for t, m in list(o.telemetry)[-20:])[10] for o in others]
        stats = (await inst.request({"type": "debug", "action": "stats"}))["result"]
        for o in others:
            await o.close()
        await press(inst, "HOLD")
        await inst.close()
        stuck.transport.abort() if hasattr(stuck, "transport") else None
        return rates, lags, stats

    rates, lags, stats = run(go())
    assert min(rates) >= 30.0, rates
    assert max(lags) < 0.1, lags  # fresh frames, not a backlog


@pytest.mark.parametrize("fault", ["inject_nan", "inject_exception"])
def test_core_fault_holds_dumps_and_tells_the_instructor(server, fault):
    async def go():
        inst = await Client.connect(server.url("instructor", TOKEN))
        pilot_or_obs = await Client.connect(server.url("observer"))
        await press(inst, "IC")
        await press(inst, "OP")
        await wait_mode(inst, "OP")
        await asyncio.sleep(0.3)
        r = await inst.request({"type": "debug", "action": fault})
        assert r["type"] == "ack"
        f = await inst.wait_for(lambda m: m["type"] == "fault", timeout=5)
        p = await inst.wait_for(lambda m: m["type"] == "printout" and "DUMP" in m["text"], timeout=5)
        m = await wait_mode(inst, "HOLD")
        op = await inst.request({"type": "button", "name": "OP"})
        assert op["type"] == "error" and "fault" in op["reason"]
        # the observer was not sent the fault message, but sees the HOLD and the DUMP
        await pilot_or_obs.wait_for(lambda m: m["type"] == "printout", timeout=5)
        with pytest.raises(asyncio.TimeoutError):
            await pilot_or_obs.wait_for(lambda m: m["type"] == "fault", timeout=0.3)
        await asyncio.sleep(1.2)
        assert inst.status["fault"]
        await press(inst, "IC")  # clears the fault
        await press(inst, "OP")
        await wait_mode(inst, "OP")
        await press(inst, "HOLD")
        await inst.close()
        await pilot_or_obs.close()
        return f, p, m

    f, p, m = run(go())
    assert f["reason"] and m["mode"] == "HOLD" and "MODE HOLD" in p["text"]
