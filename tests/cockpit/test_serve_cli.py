"""`python run_sim.py serve`, as the README's quick start runs it: it prints the pilot's and the
instructor's addresses, then `ready:` only once the server answers there (a first start
compiles the kernels for ~30 s before uvicorn listens; an address printed before it works must
say so)."""

from __future__ import annotations

import re
import subprocess
import sys
import threading
import time

import httpx

from tests.cockpit.helpers import ROOT, free_port, interrupt


def test_serve_prints_its_addresses_then_ready_once_they_answer(tmp_path):
    port = free_port()
    proc = subprocess.Popen(
        [sys.executable, str(ROOT / "run_sim.py"), "serve", "--no-browser", "--port", str(port),
         "--viser-port", "-1", "--runs-dir", str(tmp_path / "runs")],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []
    ready_at = {}

    def read():
        for line in proc.stdout:
            lines.append(line.rstrip("\n"))
            if line.startswith("ready:") and "t" not in ready_at:
                # the address must answer the moment "ready" is printed, not some time later
                ready_at["status"] = httpx.get(f"http://127.0.0.1:{port}/", timeout=5).status_code
                ready_at["t"] = time.monotonic()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        deadline = time.monotonic() + 120
        while "t" not in ready_at and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.1)
        assert "t" in ready_at, "\n".join(lines)
        assert ready_at["status"] == 200
        text = "\n".join(lines)
        pilot = re.search(r"^pilot cockpit:\s+(http://127\.0\.0\.1:\d+/)$", text, re.M)
        instructor = re.search(r"^instructor station:\s+(http://127\.0\.0\.1:\d+/instructor\?token=\S+)$", text, re.M)
        assert pilot and instructor, text
        assert pilot.group(1) == f"http://127.0.0.1:{port}/"
        assert f"ready: serving on {pilot.group(1)}" in lines
        # the order a reader relies on: the addresses, "starting", then "ready"
        order = [next(i for i, ln in enumerate(lines) if ln.startswith(p)) for p in ("pilot cockpit:", "starting", "ready:")]
        assert order == sorted(order), lines
        assert httpx.get(instructor.group(1), timeout=5).status_code == 200
    finally:
        interrupt(proc)
    assert proc.returncode == 0
