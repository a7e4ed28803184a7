#!/usr/bin/env python3
"""Soak: a long live session at 20x with everything a training day throws at the server, and
whether it stays the same: memory, and pacing overruns against the host's own floor measured
at the same time.

A fresh server (python run_sim.py serve, a subprocess, no 3D view) flies the nominal entry at
20x for ``--minutes`` (60 by default). Attached for the whole run: ``--observers`` websocket
observers (20) that read every frame, and a pilot that moves both sliders at 20 Hz (as the page
does at most). Meanwhile ``--cycles`` connect / disconnect cycles (500: observers, pilots,
instructors in turn) are spread evenly over the run, and the instructor presses IC and OP every
``--ic-op-s`` seconds (120; also whenever the entry ends). Beside it, in a process of its own,
the bare host loop of bench_host_timer.py (a 12.5 ms period with absolute deadlines, a timed
queue wait: the pacer's way of waiting, nothing else) runs for the same time, so the server's
overrun rate is read against what this machine itself gives at that moment.

Reported (measured, never asserted): the server's RSS after a one-minute warm-up, at the end,
its maximum and the growth (and the slope of a least-squares line through the samples, MB/h);
slices, overruns and overrun fraction of the server against those of the bare loop; lateness
p50 / p99 / p99.9 / max; the observers' frame rate; the cycles done and how many failed.

    /work/venv/bin/python benchmarks/bench_soak.py [--minutes 60] [--observers 20] [--cycles 500]
                                                   [--ic-op-s 120] [--json PATH]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_pacing import TOKEN, Reader, Server, print_load_average  # noqa: E402

HOST_LOOP = """
import json, sys
sys.path.insert(0, {bench!r})
from bench_host_timer import PERIOD_S, measure
late = measure("queue wait", {seconds!r})
print(json.dumps({{"slices": int(late.size), "overruns": int((late > PERIOD_S).sum()),
                  "p50_ms": float(sorted(late)[late.size // 2] * 1e3), "max_ms": float(late.max() * 1e3)}}))
"""


async def soak(minutes, n_observers, n_cycles, ic_op_s, tmp):
    import psutil

    seconds = minutes * 60.0
    srv = Server(Path(tmp) / "runs", viser=False)
    host = None
    try:
        proc = psutil.Process(srv.proc.pid)
        inst = await Reader.open(srv.url("instructor", TOKEN), keep_frames=False)
        observers = [await Reader.open(srv.url("observer"), keep_frames=False) for _ in range(n_observers)]
        pilot = await Reader.open(srv.url("pilot"), keep_frames=False)
        assert (await inst.request({"type": "time_scale", "value": 20}))["type"] == "ack"
        assert (await inst.request({"type": "button", "name": "OP"}))["type"] == "ack"
        await asyncio.sleep(min(60.0, seconds / 10))  # warm-up: imports, caches, the first footprints
        rss = [(time.perf_counter(), proc.memory_info().rss)]
        s0 = (await inst.request({"type": "debug", "action": "stats"}))["result"]
        frames0 = [o.count for o in observers]
        host = subprocess.Popen([sys.executable, "-c", HOST_LOOP.format(bench=str(Path(__file__).parent),
                                                                       seconds=seconds)],
                                stdout=subprocess.PIPE, text=True)
        t0 = time.perf_counter()
        cycles = {"done": 0, "failed": 0}
        ic_op = 0

        async def slider_pilot():
            k = 0
            while True:
                v = 3.0 * np.sin(k / 40.0)
                name = "bank_trim" if k % 2 else "tdot_cmd"
                await pilot.ws.send(json.dumps({"type": "slider", "name": name, "value": round(float(v), 3)}))
                k += 1
                await asyncio.sleep(0.025)  # two sliders, 20 Hz each

        async def cycler():
            for i in range(n_cycles):
                due = t0 + (i + 1) * seconds / (n_cycles + 1)
                await asyncio.sleep(max(0.0, due - time.perf_counter()))
                role = ("observer", "pilot", "instructor")[i % 3]
                try:
                    c = await Reader.open(srv.url(role, TOKEN if role == "instructor" else None))
                    await asyncio.sleep(0.2)
                    await c.close()
                    cycles["done"] += 1
                except Exception:
                    cycles["failed"] += 1

        tasks = [asyncio.create_task(slider_pilot()), asyncio.create_task(cycler())]
        next_ic = t0 + ic_op_s
        while time.perf_counter() - t0 < seconds:
            await asyncio.sleep(5.0)
            rss.append((time.perf_counter(), proc.memory_info().rss))
            now = time.perf_counter()
            if now >= next_ic or observers[0].last_mode == "END":
                await inst.request({"type": "button", "name": "IC"})
                await inst.request({"type": "button", "name": "OP"})
                ic_op += 1
                next_ic = now + ic_op_s
            inst.others.clear()  # replies and print-out: not kept for an hour
            pilot.others.clear()
        wall = time.perf_counter() - t0
        s1 = (await inst.request({"type": "debug", "action": "stats"}))["result"]
        for t in tasks:
            t.cancel()
        await inst.request({"type": "button", "name": "HOLD"})
        rates = [(o.count - f0) / wall for o, f0 in zip(observers, frames0)]
        for c in (*observers, pilot, inst):
            await c.close()
        out, _ = host.communicate(timeout=seconds + 120)
        host_res = json.loads(out)
    finally:
        if host is not None and host.poll() is None:
            host.kill()
        srv.stop()
    t = np.array([a for a, _ in rss]) - rss[0][0]
    mb = np.array([b for _, b in rss]) / 2**20
    slope = float(np.polyfit(t / 3600.0, mb, 1)[0]) if len(t) > 2 else 0.0
    slices, overruns = s1["slices"] - s0["slices"], s1["overruns"] - s0["overruns"]
    return {
        "minutes": wall / 60, "observers": n_observers, "cycles": cycles, "ic_op_cycles": ic_op,
        "rss_start_mb": float(mb[0]), "rss_end_mb": float(mb[-1]), "rss_max_mb": float(mb.max()),
        "rss_growth_mb": float(mb[-1] - mb[0]), "rss_slope_mb_per_h": slope,
        "server_slices": slices, "server_overruns": overruns, "server_overrun_pct": 100.0 * overruns / max(1, slices),
        "host_loop_slices": host_res["slices"], "host_loop_overruns": host_res["overruns"],
        "host_loop_overrun_pct": 100.0 * host_res["overruns"] / max(1, host_res["slices"]),
        "host_loop_max_ms": host_res["max_ms"],
        "server_overrun_reanchors": s1["overrun_reanchors"] - s0["overrun_reanchors"],
        "server_slip_s": s1["slip_s"] - s0["slip_s"],
        "lateness_run_p50_ms": s1["run_p50_ms"], "lateness_run_p99_ms": s1["run_p99_ms"],
        "lateness_run_p999_ms": s1["run_p999_ms"], "lateness_max_ms": s1["max_ms"],
        "observer_rate_hz_min": float(min(rates)), "observer_rate_hz_mean": float(np.mean(rates)),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=60.0, help="duration of the soak after its warm-up (60)")
    ap.add_argument("--observers", type=int, default=20, help="observers attached for the whole run (20)")
    ap.add_argument("--cycles", type=int, default=500, help="connect / disconnect cycles spread over the run (500)")
    ap.add_argument("--ic-op-s", type=float, default=120.0, help="IC and OP every this many seconds (120)")
    ap.add_argument("--json", default=None, help="write the result here too")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        r = asyncio.run(soak(args.minutes, args.observers, args.cycles, args.ic_op_s, tmp))
    print(json.dumps(r, indent=1))
    print_load_average()
    if args.json:
        Path(args.json).write_text(json.dumps(r, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
