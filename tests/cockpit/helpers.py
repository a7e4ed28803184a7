"""Shared helpers of the cockpit tests: a real server in a subprocess (python run_sim.py serve
on a free loopback port) and the tests' websocket client, cockpit.client's AsyncClient keeping
every message for the tests to look at."""

from __future__ import annotations

import asyncio
import math
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx

from cockpit.client import AsyncClient

ROOT = Path(__file__).resolve().parents[2]
TOKEN = "test-token-0123456789"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def interrupt(proc: subprocess.Popen, timeout=30) -> int:
    """Ctrl-C to a server process (it stops cleanly), killed if it does not within timeout."""
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    return proc.returncode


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
        self.proc.kill()  # a server left running after a failed start would load the rest of the run
        self.proc.wait()
        raise RuntimeError(f"server did not start in 180 s (its log: {self.log_path})")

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


class Client(AsyncClient):
    """cockpit.client.AsyncClient (the connection, the reader, replies matched by id) keeping
    what the tests look at: every telemetry message with its receive time (``telemetry``, while
    ``keep_telemetry``), the newest pushed ``status`` (an attribute here), and everything else
    that is not a reply to one of its requests in order (``others``, taken by ``wait_for``).
    ``request`` returns the reply whatever it is (ack or error): the tests check it."""

    def __init__(self, url, **kw):
        super().__init__(url, timeout_s=10.0, **kw)
        self.telemetry = []  # (receive time, message)
        self.status = None  # shadows AsyncClient.status(): the tests read the pushed message
        self.others = []
        self.keep_telemetry = True

    @classmethod
    async def connect(cls, url, **kw):
        c = cls(url, max_size=2**22, **kw)
        await AsyncClient.connect(c)
        await c.wait_for(lambda m: m["type"] == "hello", timeout=10)  # the first hello: c.hello
        return c

    def _dispatch(self, m):
        if super()._dispatch(m):
            return True
        kind = m.get("type")
        if kind == "telemetry":
            if self.keep_telemetry:
                self.telemetry.append((time.perf_counter(), m))
        elif kind == "status":
            self.status = m
        else:
            self.others.append(m)
        return False

    @property
    def _task(self):  # the reader (the name these tests have used for it)
        return self._reader_task

    async def wait_for(self, pred, timeout=5.0, consume=True):
        def find():
            for i, m in enumerate(self.others):
                if pred(m):
                    if consume:
                        del self.others[i]
                    return m
            return None

        return await self._until(find, timeout, "a message")

    async def request(self, obj, timeout=10.0):
        """Send with an id; the ack or error that answers it."""
        return await self.exchange(obj, timeout)

    async def latest(self, timeout=5.0):
        t0 = time.perf_counter()
        n = len(self.telemetry)
        while len(self.telemetry) == n:
            if time.perf_counter() - t0 > timeout:
                raise TimeoutError("no telemetry")
            await asyncio.sleep(0.005)
        return self.telemetry[-1][1]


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


# twice the worst rate at which a bare 12.5 ms sleep missed its period on these VMs (benchmarks/bench_host_timer.py)
HOST_BURST_MISS_RATE = 0.08


def overruns_within_quiet_bound(during_over: int, during_slices: int, quiet_over: int, quiet_slices: int) -> bool:
    """Overruns in a loaded window no more than a quiet window of the same run predicts: this VM
    misses a bare 12.5 ms sleep by more than a period 2-4 % of the time on its own
    (benchmarks/bench_host_timer.py), in bursts, so the expected count lam from the quiet rate is
    allowed 2 + 2 lam + 3 sqrt(lam) (bursts spread the count wider than Poisson). A path that
    blocked the core (say 20 ms per event) would overrun most slices. The quiet rate is taken at
    its 95 % upper bound, (k + 3) / n (the rule of three at k = 0): a short quiet window that
    happened to see none (0 of 641 slices, seen in a full-suite run) says the rate is below ~0.5 %,
    not that it is zero."""
    lam = during_slices * (quiet_over + 3) / max(1, quiet_slices)
    # a 4 s quiet window cannot sample the host's bursts, and in the suite the other worker's
    # load changes over a long loaded window: so the bound is at least twice the worst bare-timer
    # miss rate seen on these VMs (4 %), still far under the "most slices" a blocking path overruns
    # (a CI run's flood counted 288 of 8,601, 3.3 %, against 1 of 321 quiet)
    return during_over <= max(2 + 2 * lam + 3 * math.sqrt(lam), HOST_BURST_MISS_RATE * during_slices)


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
