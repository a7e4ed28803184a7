#!/usr/bin/env python3
"""Subscriptions: the bandwidth to a client that asked for 3 channels at 10 Hz against a
full-rate observer (every channel of every frame), and what each kind costs the server.

A fresh server (python run_sim.py serve, subprocess, no 3D view) flies the nominal entry at 20x.

1. **Bandwidth**, both clients connected at once for ``--seconds``: a default observer and a
   subscriber to ``h_ft, v_fps, alpha_deg`` at 10 Hz (cockpit.client.AsyncClient both). Per
   client: telemetry messages and bytes a second, all bytes a second (status, print-out and the
   predictor's footprints too, which every client gets), and the mean telemetry message size.
2. **Server CPU**, ``--clients`` of one kind connected for ``--seconds``, then of the other,
   ``--repeats`` times interleaved: the server process's CPU time a second (psutil) and the
   messages it delivered. A baseline with no client beside the instructor is measured first.

Bytes are counted as the JSON text received (ASCII, so characters = bytes), without the
websocket framing (2-4 bytes a message) and TCP/IP. Measures, never asserts; on the shared
2-core machine absolute figures are depressed by the other load: compare the ratios.

    /work/venv/bin/python benchmarks/bench_subscription.py [--seconds 15] [--clients 10] [--repeats 2] [--json PATH]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import sys
import tempfile
import time
from pathlib import Path

import psutil

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_pacing import TOKEN, Server, print_load_average  # noqa: E402

from cockpit.client import AsyncClient  # noqa: E402

CHANNELS = ["h_ft", "v_fps", "alpha_deg"]
RATE_HZ = 10.0


def counters(c: AsyncClient) -> dict:
    return {"bytes": c.bytes_received, "telemetry_bytes": c.telemetry_bytes, "telemetry": c.telemetry_received,
            "messages": c.messages_received}


def per_second(before: dict, after: dict, span: float) -> dict:
    return {k: (after[k] - before[k]) / span for k in before}


async def open_client(srv, subscribed: bool) -> AsyncClient:
    c = await AsyncClient(srv.base, role="observer").connect()
    if subscribed:
        await c.subscribe(CHANNELS, RATE_HZ)
    return c


async def measure(clients, proc, seconds):
    await asyncio.sleep(1.0)  # the subscription's first frames, the connection's hello behind us
    before = [counters(c) for c in clients]
    cpu0, t0 = proc.cpu_times(), time.perf_counter()
    await asyncio.sleep(seconds)
    cpu1, t1 = proc.cpu_times(), time.perf_counter()
    span = t1 - t0
    rates = [per_second(b, counters(c), span) for b, c in zip(before, clients)]
    cpu = (cpu1.user + cpu1.system - cpu0.user - cpu0.system) / span
    return rates, cpu, span


async def run(seconds, n_clients, repeats):
    out = {"seconds": seconds, "clients": n_clients, "channels": CHANNELS, "rate_hz": RATE_HZ, "server_cpu": []}
    with tempfile.TemporaryDirectory() as tmp:
        srv = Server(Path(tmp) / "runs", viser=False)
        proc = psutil.Process(srv.proc.pid)
        try:
            async with AsyncClient(srv.base, role="instructor", token=TOKEN) as inst:
                await inst.time_scale(20)
                await inst.press("OP")
                full, sub = await open_client(srv, False), await open_client(srv, True)
                (r_full, r_sub), _, span = await measure([full, sub], proc, seconds)
                out["bandwidth"] = {"span_s": span, "full": r_full, "subscribed": r_sub}
                await full.close()
                await sub.close()
                _, cpu, _ = await measure([], proc, seconds)
                out["server_cpu"].append({"kind": "none", "cpu_s_per_s": cpu, "delivered_per_s": 0.0})
                for _ in range(repeats):
                    for subscribed in (False, True):
                        cs = [await open_client(srv, subscribed) for _ in range(n_clients)]
                        rates, cpu, _ = await measure(cs, proc, seconds)
                        out["server_cpu"].append({"kind": "subscribed" if subscribed else "full", "cpu_s_per_s": cpu,
                                                  "delivered_per_s": sum(r["telemetry"] for r in rates),
                                                  "telemetry_bytes_per_s": sum(r["telemetry_bytes"] for r in rates)})
                        for c in cs:
                            await c.close()
                if (await inst.status())["mode"] == "OP":
                    await inst.press("HOLD")
        finally:
            srv.stop()
    return out


def report(r):
    b = r["bandwidth"]
    f, s = b["full"], b["subscribed"]
    print(f"bandwidth over {b['span_s']:.1f} s at 20x (both clients connected at once):")
    print(f"  {'':28s} {'telemetry msg/s':>15s} {'telemetry B/s':>14s} {'B/msg':>7s} {'all B/s':>10s}")
    for name, x in (("full-rate observer", f), (f"{len(r['channels'])} channels at {r['rate_hz']:g} Hz", s)):
        size = x["telemetry_bytes"] / x["telemetry"] if x["telemetry"] else float("nan")
        print(f"  {name:28s} {x['telemetry']:15.1f} {x['telemetry_bytes']:14.0f} {size:7.0f} {x['bytes']:10.0f}")
    print(f"  ratio full / subscribed: telemetry bytes {f['telemetry_bytes'] / s['telemetry_bytes']:.0f}x, "
          f"messages {f['telemetry'] / s['telemetry']:.1f}x, all bytes {f['bytes'] / s['bytes']:.1f}x")
    print(f"server CPU with {r['clients']} clients of one kind ({r['seconds']:g} s each, interleaved):")
    for x in r["server_cpu"]:
        print(f"  {x['kind']:10s} {x['cpu_s_per_s']:6.3f} CPU-s/s   {x['delivered_per_s']:8.1f} telemetry msg/s delivered")
    print_load_average()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=15.0)
    ap.add_argument("--clients", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    r = asyncio.run(run(args.seconds, args.clients, args.repeats))
    report(r)
    if args.json:
        Path(args.json).write_text(json.dumps(r, indent=2))


if __name__ == "__main__":
    main()
