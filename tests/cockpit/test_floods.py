"""Floods on a live server at 20x: an unauthenticated pilot sends 100,000 slider messages in about
10 s while 10,000 ``GET /api/status`` arrive. The server must stay bounded: its memory grows
< 20 MB, the journal gains at most one entry per input per frame (the rate limit drops most of
the flood unparsed, the coalescer and the executive keep the newest value per input per
frame), the session keeps flying, and the pacing overruns during the flood are no more than a
quiet window of the same run predicts (the same statistical bound as the connect-cycle test of
test_robustness.py: this VM misses a bare 12.5 ms sleep 2-4 % of the time on its own)."""

from __future__ import annotations

import asyncio
import collections
import json
import math
import random
import time

import httpx
import psutil
import websockets

from tests.cockpit.helpers import (Client, ServerProcess, instructor_flying_at_20x, overruns_within_quiet_bound,
                                   pacer_stats, press, run)

SLIDER_MESSAGES = 100_000
STATUS_REQUESTS = 10_000
FLOOD_S = 10.0
QUIET_S = 4.0
RSS_BOUND_MB = 20.0


async def slider_flood(url: str, n: int, seconds: float) -> dict:
    """n slider messages from an unauthenticated pilot, paced evenly over ``seconds`` (slower
    if the server reads slower: TCP holds the rest back), reconnecting whenever the server
    closes the connection (a flood is closed, 1008: a persistent attacker comes back).
    Counts what comes back and how each connection ended."""
    rng = random.Random(14)
    got = collections.Counter()
    closes = collections.Counter()
    # small values (the session is in auto: tdot_cmd does nothing, a few degrees of bank trim
    # leave the entry on its way), so the flight outlasts the test
    msgs = [json.dumps({"type": "slider", "name": "tdot_cmd", "value": round(rng.uniform(-5, 5), 3)}) if i % 2 else
            json.dumps({"type": "slider", "name": "bank_trim", "value": round(rng.uniform(-3, 3), 3)})
            for i in range(n)]

    async def reader(ws):
        try:
            async for text in ws:
                m = json.loads(text)
                got[m["type"]] += 1
                if m["type"] == "error":
                    got["rate_limit_errors"] += m["reason"].startswith("rate limit")
                if m["type"] == "hello":
                    got[f"joined_as_{m['role']}"] += 1
        except websockets.ConnectionClosed:
            pass

    async def connect():
        ws = await websockets.connect(url, max_size=2**22)
        return ws, asyncio.create_task(reader(ws))

    ws, task = await connect()
    t0 = time.perf_counter()
    i, chunk = 0, 200
    while i < n:
        try:
            for m in msgs[i:i + chunk]:
                await ws.send(m)
                i += 1
        except websockets.ConnectionClosed:
            await task
            closes[ws.close_code] += 1
            ws, task = await connect()
            continue
        ahead = t0 + i * seconds / n - time.perf_counter()
        await asyncio.sleep(max(0.0, ahead))  # at least a turn for the reader (send need not wait)
    sent_s = time.perf_counter() - t0
    await ws.close()
    await asyncio.wait_for(task, 10)
    return {"sent_s": sent_s, "replies": dict(got), "closes": dict(closes)}


async def status_flood(base: str, n: int, seconds: float, workers: int = 8) -> dict:
    codes = collections.Counter()
    t0 = time.perf_counter()

    async def worker(k):
        async with httpx.AsyncClient(base_url=base, timeout=10) as http:
            for i in range(k, n, workers):
                ahead = t0 + i * seconds / n - time.perf_counter()
                if ahead > 0:
                    await asyncio.sleep(ahead)
                r = await http.get("/api/status")
                codes[r.status_code] += 1

    await asyncio.gather(*(worker(k) for k in range(workers)))
    return {"codes": dict(codes), "s": time.perf_counter() - t0}


async def _fresh_pilot(srv):
    c = await Client.connect(srv.url("pilot"))
    r = await c.request({"type": "ping"})
    await c.close()
    return c.hello["role"], r["type"]


def journal_inputs(path) -> list[dict]:
    out = []
    for line in path.read_text().splitlines()[1:]:
        e = json.loads(line)
        if e.get("type") in ("input", "control", "refused"):
            out.append(e)
    return out


def test_slider_and_status_floods_leave_the_server_bounded(tmp_path):
    srv = ServerProcess(tmp_path / "runs")  # the default rate limit
    try:
        proc = psutil.Process(srv.proc.pid)

        stats = pacer_stats

        async def go():
            inst = await instructor_flying_at_20x(srv)
            s0 = await stats(inst)
            await asyncio.sleep(QUIET_S)
            s1 = await stats(inst)
            rss0 = proc.memory_info().rss
            t_before = (await inst.request({"type": "debug", "action": "state_hash"}))["result"]
            t_before["wall"] = time.perf_counter()
            # each flood in a thread and event loop of its own, so that neither waits for the other here
            flood, polls = await asyncio.gather(
                asyncio.to_thread(asyncio.run, slider_flood(srv.url("pilot"), SLIDER_MESSAGES, FLOOD_S)),
                asyncio.to_thread(asyncio.run, status_flood(srv.base, STATUS_REQUESTS, FLOOD_S)))
            s2 = await stats(inst)
            rss1 = proc.memory_info().rss
            t_after = (await inst.request({"type": "debug", "action": "state_hash"}))["result"]
            t_after["wall"] = time.perf_counter()
            await asyncio.sleep(QUIET_S)
            s3 = await stats(inst)
            mode = (await inst.request({"type": "debug", "action": "state_hash"}))["result"]["mode"]
            if mode == "OP":
                await press(inst, "HOLD")
            await asyncio.sleep(0.5)
            await asyncio.sleep(1.2)  # a status published after it
            end = {k: inst.status[k] for k in ("mode", "end_reason", "fault")}
            run_name = inst.status["recording"]["run"]
            seat = await _fresh_pilot(srv)
            await inst.close()
            return s0, s1, s2, s3, rss0, rss1, t_before, t_after, flood, polls, mode, run_name, seat, end

        s0, s1, s2, s3, rss0, rss1, t_before, t_after, flood, polls, mode, run_name, seat, end = run(go())
    finally:
        srv.stop()

    growth_mb = (rss1 - rss0) / 2**20
    quiet_over = (s1["overruns"] - s0["overruns"]) + (s3["overruns"] - s2["overruns"])
    quiet_slices = (s1["slices"] - s0["slices"]) + (s3["slices"] - s2["slices"])
    during_over, during_slices = s2["overruns"] - s1["overruns"], s2["slices"] - s1["slices"]
    flown_s = (t_after["tick"] - t_before["tick"]) / 64000
    inputs = journal_inputs(srv.runs_dir / run_name / "journal.jsonl")
    per_frame = collections.Counter((e["frame"], e.get("name") or e["type"]) for e in inputs)
    print(f"\nslider flood: {SLIDER_MESSAGES} sent in {flood['sent_s']:.1f} s, replies {flood['replies']}, "
          f"connections closed {flood['closes']}; "
          f"status: {polls['codes']} in {polls['s']:.1f} s; RSS growth {growth_mb:.1f} MiB; journal inputs "
          f"{len(inputs)}, most per input per frame {max(per_frame.values(), default=0)}; flown {flown_s:.0f} s; "
          f"overruns {during_over} of {during_slices} during, {quiet_over} of {quiet_slices} quiet")
    assert polls["codes"] == {200: STATUS_REQUESTS}
    assert growth_mb < RSS_BOUND_MB, growth_mb
    # by construction: the newest value per input per frame, and nothing refused to journal
    assert inputs and max(per_frame.values()) == 1, per_frame.most_common(3)
    assert not [e for e in inputs if e["type"] == "refused"]
    # the flooder was told, at most once a second per connection (a connection that floods at
    # 5x its limit for a second is closed: 1008, or 1006 when the close frame is lost in the
    # flood's backlog; the flooder then reconnects)
    n_conn = 1 + sum(flood["closes"].values())
    assert 1 <= flood["replies"].get("rate_limit_errors", 0) <= n_conn * (math.ceil(flood["sent_s"]) + 2), flood
    # and the pilot's seat is free again for the next pilot
    assert seat == ("pilot", "pong"), seat
    # the session kept flying at 20x (slip allowed: the pacer re-anchors on a stall of the box),
    # or, where the floods outlast the entry (a box shared with other work: the 10,000 requests
    # took 375 s there), flew on to the entry's own end, with no fault
    assert end["fault"] is None, end
    if mode == "OP":
        assert flown_s > 0.5 * 20 * (t_after["wall"] - t_before["wall"]), flown_s
    else:
        assert mode == "END" and end["end_reason"] == "end_of_entry_velocity" and flown_s > 1000.0, (end, flown_s)
    assert during_slices > 100
    assert overruns_within_quiet_bound(during_over, during_slices, quiet_over, quiet_slices), \
        (during_over, during_slices, quiet_over, quiet_slices)
