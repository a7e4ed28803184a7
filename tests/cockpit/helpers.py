"""Shared helpers of the cockpit tests: a real server in a subprocess (python run_sim.py serve
on a free loopback port) and a small websocket client on the `websockets` library."""

from __future__ import annotations

import asyncio
import json
import math
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import websockets

ROOT = Path(__file__).resolve().parents[2]
TOKEN = "test-token-0123456789"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class ServerProcess:
    """``token_args``: how the token is given (``--token TOKEN`` unless told otherwise: a
    ``--token-file`` or nothing, with ``env`` carrying TRFCS_TOKEN)."""

    def __init__(self, runs_dir, scenario="nominal", viser_port=None, extra=(), token_args=("--token", TOKEN),
                 env=None):
        self.port = free_port()
        self.viser_port = viser_port
        self.runs_dir = Path(runs_dir)
        args = [sys.executable, str(ROOT / "run_sim.py"), "serve", "--port", str(self.port), "--no-browser",
                *token_args, "--runs-dir", str(runs_dir), "--scenario", scenario, "--test-hooks",
                "--viser-port", str(viser_port if viser_port is not None else -1), *extra]
        self.log_path = self.runs_dir.parent / f"server-{self.port}.log"
        self.log = open(self.log_path, "w") if self.runs_dir.parent.exists() else None
        self.proc = subprocess.Popen(args, cwd=ROOT, stdout=self.log or subprocess.DEVNULL,
                                     stderr=subprocess.STDOUT, env=env)
        self.base = f"http://127.0.0.1:{self.port}"
        self.ws_base = f"ws://127.0.0.1:{self.port}/ws"
        deadline = time.monotonic() + 180  # a first start compiles; a shared box is slow
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"server exited with {self.proc.returncode}")
            try:
                if httpx.get(self.base + "/api/status", timeout=1).status_code == 200:
                    return
            except httpx.HTTPError:
                pass
            time.sleep(0.1)
        raise RuntimeError("server did not start")

    def status(self) -> dict:
        return httpx.get(self.base + "/api/status", timeout=5).json()

    def stop(self, timeout=20):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if self.log:
            self.log.close()
        return self.proc.returncode

    def url(self, role="observer", token=None):
        q = f"?role={role}"
        if token:
            q += f"&token={token}"
        return self.ws_base + q


class Client:
    """A websocket client that sorts what it receives: the newest telemetry and status, the
    rest (replies, print-out, faults) in order."""

    def __init__(self, ws):
        self.ws = ws
        self.hello = None
        self.telemetry = []  # (receive time, message)
        self.status = None
        self.others = []
        self._next_id = 1
        self._cond = asyncio.Condition()
        self._task = None
        self.keep_telemetry = True

    @classmethod
    async def connect(cls, url, **kw):
        ws = await websockets.connect(url, max_size=2**22, **kw)
        c = cls(ws)
        c._task = asyncio.create_task(c._reader())
        c.hello = await c.wait_for(lambda m: m["type"] == "hello", timeout=10)
        return c

    async def _reader(self):
        try:
            async for text in self.ws:
                m = json.loads(text)
                now = time.perf_counter()
                async with self._cond:
                    if m["type"] == "telemetry":
                        if self.keep_telemetry:
                            self.telemetry.append((now, m))
                    elif m["type"] == "status":
                        self.status = m
                    else:
                        self.others.append(m)
                    self._cond.notify_all()
        except websockets.ConnectionClosed:
            pass
        finally:
            async with self._cond:
                self._cond.notify_all()

    async def wait_for(self, pred, timeout=5.0, consume=True):
        async def find():
            async with self._cond:
                while True:
                    for i, m in enumerate(self.others):
                        if pred(m):
                            if consume:
                                del self.others[i]
                            return m
                    if self._task.done():
                        raise ConnectionError(f"connection closed ({self.ws.close_code})")
                    await self._cond.wait()
        return await asyncio.wait_for(find(), timeout)

    async def send(self, obj):
        await self.ws.send(obj if isinstance(obj, (str, bytes)) else json.dumps(obj))

    async def request(self, obj, timeout=10.0):
        """Send with an id; the ack or error that answers it."""
        mid = self._next_id
        self._next_id += 1
        await self.send({**obj, "id": mid})
        return await self.wait_for(lambda m: m.get("id") == mid and m["type"] in ("ack", "error", "recordings",
                                                                                   "pong"), timeout)

    async def latest(self, timeout=5.0):
        t0 = time.perf_counter()
        n = len(self.telemetry)
        while len(self.telemetry) == n:
            if time.perf_counter() - t0 > timeout:
                raise TimeoutError("no telemetry")
            await asyncio.sleep(0.005)
        return self.telemetry[-1][1]

    async def close(self):
        await self.ws.close()
        if self._task:
            try:
                await asyncio.wait_for(self._task, 5)
            except Exception:
                pass


async def press(c: Client, name: str):
    r = await c.request({"type": "button", "name": name})
    assert r["type"] == "ack", r
    return r


async def wait_mode(c: Client, mode: str, timeout=5.0):
    t0 = time.perf_counter()
    while True:
        m = await c.latest(timeout)
        if m["mode"] == mode:
            return m
        if time.perf_counter() - t0 > timeout:
            raise TimeoutError(f"mode stayed {m['mode']}, not {mode}")


async def pacer_stats(c: Client) -> dict:
    """The pacing statistics (debug stats; the server runs with --test-hooks)."""
    return (await c.request({"type": "debug", "action": "stats"}))["result"]


async def instructor_flying_at_20x(server) -> Client:
    """An instructor (telemetry not kept) who pressed IC, set 20x and pressed OP, one second ago."""
    inst = await Client.connect(server.url("instructor", TOKEN))
    inst.keep_telemetry = False
    await press(inst, "IC")
    assert (await inst.request({"type": "time_scale", "value": 20}))["type"] == "ack"
    await press(inst, "OP")
    await asyncio.sleep(1.0)
    return inst


def overruns_within_quiet_bound(during_over: int, during_slices: int, quiet_over: int, quiet_slices: int) -> bool:
    """Overruns in a loaded window no more than a quiet window of the same run predicts: this VM
    misses a bare 12.5 ms sleep by more than a period 2-4 % of the time on its own
    (benchmarks/bench_host_timer.py), in bursts, so the expected count lam from the quiet rate is
    allowed 2 + 2 lam + 3 sqrt(lam) (bursts spread the count wider than Poisson). A path that
    blocked the core (say 20 ms per event) would overrun most slices."""
    lam = during_slices * quiet_over / max(1, quiet_slices)
    return during_over <= 2 + 2 * lam + 3 * math.sqrt(lam)


async def state_hash(c: Client) -> str:
    r = await c.request({"type": "debug", "action": "state_hash"})
    assert r["type"] == "ack", r
    return r["result"]["state_sha256"]


def run(coro):
    """asyncio.run in a thread of its own: another test module (Playwright's sync API) may
    have left an event loop running in this one."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(1) as pool:
        return pool.submit(asyncio.run, coro).result()
