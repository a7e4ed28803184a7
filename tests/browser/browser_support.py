"""What the browser tests share besides their fixtures (those are in conftest.py): the Chromium
location and flags, the cockpit server as a subprocess, a websocket client, page helpers.

A module of its own, imported as ``tests.browser.browser_support``, so that a test module's import
does not depend on which folder's conftest pytest happened to load first.
"""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from collections import deque


ROOT = pathlib.Path(__file__).resolve().parents[2]
ARTIFACTS = ROOT / "artifacts"
SCREENSHOTS = ARTIFACTS / "screenshots"
# TRFCS_CHROMIUM: another Chromium build to drive (tests/test_ci.py points it at nothing)
CHROMIUM = os.environ.get("TRFCS_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
TOKEN = "browser-test-token"

IN_CI = os.environ.get("CI", "").strip().lower() in ("1", "true", "yes")


def _missing() -> str | None:
    """Why the browser tests cannot run here (None: they can)."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError as exc:
        return f"playwright is not installed ({exc})"
    if not os.path.exists(CHROMIUM):
        return "Debian's chromium is not installed (apt-get install chromium)"
    return None


MISSING = _missing()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """`python run_sim.py serve` as a subprocess; restartable on the same ports."""

    def __init__(self, tmp: pathlib.Path, viser: bool = True, host: str | None = None):
        self.host = host  # None: serve's default (127.0.0.1)
        self.port = free_port()
        self.viser_port = free_port() if viser else -1
        self.runs = tmp / "runs"
        self.log_path = tmp / f"server-{self.port}.log"
        self.proc = None

    @property
    def base(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def start(self, timeout=90.0):
        log = open(self.log_path, "ab")
        self.proc = subprocess.Popen(
            [sys.executable, "run_sim.py", "serve", "--port", str(self.port), "--viser-port", str(self.viser_port),
             "--no-browser", "--token", TOKEN, "--runs-dir", str(self.runs),
             *(["--host", self.host] if self.host else [])],
            cwd=ROOT, stdout=log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"server exited: {self.log_path.read_text()[-2000:]}")
            try:
                with urllib.request.urlopen(self.base + "/api/status", timeout=2) as r:
                    if r.status == 200:
                        return self
            except OSError:
                time.sleep(0.25)
        self.stop()  # never leave a half-started server loading the rest of the run
        raise RuntimeError(f"server did not start in {timeout} s: {self.log_path.read_text()[-2000:]}")

    def stop(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        self.proc = None

    def status(self) -> dict:
        with urllib.request.urlopen(self.base + "/api/status", timeout=5) as r:
            return json.load(r)

    def wait_no_pilot(self, timeout=5.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if not self.status().get("pilot_connected"):
                return
            time.sleep(0.1)


class WsClient:
    """A websocket client of the server (the instructor by default), reading in a thread."""

    def __init__(self, server: Server, role="instructor", token=TOKEN):
        from websockets.sync.client import connect

        url = f"ws://127.0.0.1:{server.port}/ws?role={role}" + (f"&token={token}" if token else "")
        self.ws = connect(url, max_size=None, open_timeout=10)
        self.messages: deque = deque(maxlen=5000)
        self.last: dict = {}
        self._stop = False
        self._t = threading.Thread(target=self._read, daemon=True)
        self._t.start()

    def _read(self):
        try:
            for text in self.ws:
                m = json.loads(text)
                self.last[m.get("type")] = m
                if m.get("type") != "telemetry":
                    self.messages.append(m)
        except Exception:
            pass

    def send(self, msg: dict):
        self.ws.send(json.dumps(msg))

    def wait_for(self, pred, timeout=10.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for m in list(self.messages):
                if pred(m):
                    return m
            time.sleep(0.02)
        raise AssertionError("message not received in time")

    def press(self, name: str, expect_ok=True, timeout=10.0):
        self.messages.clear()
        self.send({"type": "button", "name": name})
        m = self.wait_for(lambda m: m.get("type") in ("ack", "error"), timeout)
        if expect_ok:
            assert m["type"] == "ack", m
        return m

    def telemetry(self) -> dict:
        return self.last.get("telemetry") or {}

    def wait_mode(self, mode: str, timeout=10.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.telemetry().get("mode") == mode:
                return
            time.sleep(0.02)
        raise AssertionError(f"mode {mode} not reached: {self.telemetry().get('mode')}")

    def close(self):
        self.ws.close()


def at_ic(instructor: WsClient):
    """Reset the shared server to IC (from any mode)."""
    if instructor.telemetry().get("mode") != "IC":
        instructor.press("IC")
    instructor.wait_mode("IC")


def open_pilot(new_page, server, query="?view3d=off"):
    page = new_page("/")
    page.goto(server.base + "/" + query)
    page.wait_for_function("window.trfcs && window.trfcs.client && window.trfcs.client.state === 'open'", timeout=15000)
    page.wait_for_function("document.querySelectorAll('[data-meter]').length === 14", timeout=10000)
    page.wait_for_function("window.trfcs.telemetryCount > 3", timeout=10000)
    role = page.evaluate("window.trfcs.client.hello.role")
    assert role == "pilot", f"joined as {role}"
    return page


def save_artifact(name: str, data):
    ARTIFACTS.mkdir(exist_ok=True)
    path = ARTIFACTS / name
    path.write_text(json.dumps(data, indent=2))
    return path
