#!/usr/bin/env python3
"""Pacing under load: N-minute live runs at 20x and 1x with websocket clients attached.

For each time scale a fresh server (python run_sim.py serve, a subprocess, the 3D view on
unless --no-viser) flies the nominal entry with ``--clients`` observers reading every frame;
when the entry ends (about 130 s of wall time at 20x) the instructor presses IC and OP and it
flies again, so the pacing is exercised for the whole duration. Reported (measured, never
asserted): slices, overruns (a slice published more than one slice late), re-anchors on
overrun and the slip they reported, lateness p50 / p99 / p99.9 / max over the whole run (the
server's histogram), the drift of simulated time against the wall clock seen by a client
(simulated time / scale vs receive time, less the reported slip), the rate each client got and
the frame -> client latency.

    /work/venv/bin/python benchmarks/bench_pacing.py --minutes 2 [--scales 20,1] [--clients 5] [--json PATH]
"""

from __future__ import annotations

import argparse
import os
import asyncio
import json
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
TOKEN = "bench-token"



async def hold_and_close(inst, clients):
    """End a measured session: HOLD, then close every client and the instructor."""
    await inst.request({"type": "button", "name": "HOLD"})
    for c in clients:
        await c.close()
    await inst.close()


def print_load_average():
    try:
        load = os.getloadavg()
        print(f"load average at the end: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} CPUs")
    except OSError:
        pass

def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """python run_sim.py serve on free loopback ports, recording into a temporary folder."""

    def __init__(self, runs_dir, viser=True, extra=()):
        import httpx

        self.port = free_port()
        vport = free_port() if viser else -1
        self.proc = subprocess.Popen(
            [sys.executable, str(ROOT / "run_sim.py"), "serve", "--port", str(self.port), "--viser-port", str(vport),
             "--no-browser", "--token", TOKEN, "--runs-dir", str(runs_dir), "--test-hooks", *extra],
            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.base = f"http://127.0.0.1:{self.port}"
        for _ in range(600):
            try:
                if httpx.get(self.base + "/api/status", timeout=1).status_code == 200:
                    return
            except httpx.HTTPError:
                time.sleep(0.1)
        raise RuntimeError("server did not start")

    def url(self, role, token=None):
        return f"ws://127.0.0.1:{self.port}/ws?role={role}" + (f"&token={token}" if token else "")

    def status(self):
        import httpx

        return httpx.get(self.base + "/api/status", timeout=10).json()

    def stop(self):
        self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(30)
        except subprocess.TimeoutExpired:
            self.proc.kill()


class Reader:
    """A websocket client that keeps (receive time, t_s, mode, wall_s) of every telemetry frame,
    or with ``keep_frames=False`` only counts them and notes the last mode (for long runs)."""

    def __init__(self, ws, keep_frames=True):
        self.ws = ws
        self.frames = []
        self.others = []
        self.keep_frames = keep_frames
        self.count = 0
        self.last_mode = None
        self.task = asyncio.create_task(self._run())

    @classmethod
    async def open(cls, url, keep_frames=True):
        import websockets

        return cls(await websockets.connect(url, max_size=2**22), keep_frames)

    async def _run(self):
        import websockets

        try:
            async for text in self.ws:
                now = time.perf_counter()
                if text.startswith('{"type":"telemetry"'):
                    self.count += 1
                    if self.keep_frames:
                        m = json.loads(text)
                        self.frames.append((now, m["t_s"], m["mode"], m["wall_s"]))
                    else:  # no parse: twenty observers for an hour would load the benchmark itself
                        i = text.find('"mode":"')
                        self.last_mode = text[i + 8:text.index('"', i + 8)] if i >= 0 else None
                else:
                    self.others.append(json.loads(text))
        except websockets.ConnectionClosed:
            pass

    async def request(self, obj, timeout=10):
        mid = len(self.others) + 1000 + int(time.perf_counter() * 1000) % 100000
        await self.ws.send(json.dumps({**obj, "id": mid}))
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < timeout:
            for m in self.others:
                if m.get("id") == mid:
                    return m
            await asyncio.sleep(0.005)
        raise TimeoutError(obj)

    async def close(self):
        await self.ws.close()


def drift_of(frames, scale, slips):
    """Per flown segment (OP, t_s increasing): the offset receive time - t_s / scale relative to
    the segment's start, less the slip the server reported meanwhile (``slips``: (time, slip_s)
    polled every second). Returns (median |offset|, offset at the end of the last segment), ms."""
    import bisect

    times = [t for t, _ in slips]

    def slip_at(t):
        i = bisect.bisect_right(times, t) - 1
        return slips[i][1] if i >= 0 else 0.0

    segs, cur = [], []
    for f in frames:
        if f[2] != "OP":
            if cur:
                segs.append(cur)
            cur = []
            continue
        if cur and f[1] < cur[-1][1]:
            segs.append(cur)
            cur = []
        cur.append(f)
    if cur:
        segs.append(cur)
    offs, last = [], 0.0
    for seg in segs:
        if len(seg) < 10:
            continue
        w0, t0 = seg[0][0], seg[0][1]
        s0 = slip_at(w0)
        off = np.array([(w - w0) - (t - t0) / scale - (slip_at(w) - s0) for w, t, _, _ in seg])
        offs.append(np.abs(off))
        last = float(off[-1])
    return (float(np.median(np.concatenate(offs))) * 1e3 if offs else 0.0), last * 1e3


async def one_run(scale, minutes, n_clients, viser, tmp):
    srv = Server(Path(tmp) / f"runs-{scale}x", viser=viser)
    try:
        inst = await Reader.open(srv.url("instructor", TOKEN))
        clients = [await Reader.open(srv.url("pilot" if i == 0 else "observer")) for i in range(n_clients)]
        await asyncio.sleep(0.5)
        assert (await inst.request({"type": "time_scale", "value": scale}))["type"] == "ack"
        assert (await inst.request({"type": "button", "name": "OP"}))["type"] == "ack"
        s0 = (await inst.request({"type": "debug", "action": "stats"}))["result"]
        t_start = time.perf_counter()
        restarts = 0
        slips = [(time.perf_counter(), s0["slip_s"])]
        while time.perf_counter() - t_start < minutes * 60:
            await asyncio.sleep(1.0)
            st = (await inst.request({"type": "debug", "action": "stats"}))["result"]
            slips.append((time.perf_counter(), st["slip_s"]))
            last = clients[0].frames[-1] if clients[0].frames else None
            if last and last[2] == "END":
                restarts += 1
                await inst.request({"type": "button", "name": "IC"})
                await inst.request({"type": "button", "name": "OP"})
        wall = time.perf_counter() - t_start
        s1 = (await inst.request({"type": "debug", "action": "stats"}))["result"]
        status = srv.status()
        await hold_and_close(inst, clients)
    finally:
        srv.stop()
    rates = [sum(1 for f in c.frames if f[0] - t_start >= 0) / wall for c in clients]
    lat = np.concatenate([[f[0] - f[3] for f in c.frames if f[0] >= t_start] for c in clients]) * 1e3
    med, last = drift_of([f for f in clients[0].frames if f[0] >= t_start], scale, slips)
    return {
        "time_scale": scale, "minutes": wall / 60, "clients": n_clients, "viser": viser, "restarts": restarts,
        "slices": s1["slices"] - s0["slices"], "overruns": s1["overruns"] - s0["overruns"],
        "late_slices_2ms": s1["late_slices"] - s0["late_slices"],
        "overrun_reanchors": s1["overrun_reanchors"] - s0["overrun_reanchors"],
        "slip_s": s1["slip_s"] - s0["slip_s"],
        "lateness_run_p50_ms": s1["run_p50_ms"], "lateness_run_p99_ms": s1["run_p99_ms"],
        "lateness_run_p999_ms": s1["run_p999_ms"], "lateness_max_ms": s1["max_ms"],
        "compute_p99_ms": s1["compute_p99_ms"], "priority": status["pacing"].get("priority"),
        "client_drift_median_ms": med, "client_drift_end_ms": last,
        "client_rate_hz_min": min(rates), "client_rate_hz_mean": float(np.mean(rates)),
        "latency_p50_ms": float(np.percentile(lat, 50)), "latency_p99_ms": float(np.percentile(lat, 99)),
        "scene3d_rate_hz": status["scene3d"].get("rate_hz"),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=10.0, help="duration of each run (10)")
    ap.add_argument("--scales", default="20,1", help="time scales to run, in order (20,1)")
    ap.add_argument("--clients", type=int, default=5, help="websocket clients attached (5)")
    ap.add_argument("--no-viser", action="store_true", help="without the 3D view")
    ap.add_argument("--json", default=None, help="write the results here too")
    args = ap.parse_args()
    import tempfile

    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for scale in (int(s) for s in args.scales.split(",")):
            r = asyncio.run(one_run(scale, args.minutes, args.clients, not args.no_viser, tmp))
            results.append(r)
            print(json.dumps(r, indent=1))
    print_load_average()
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
