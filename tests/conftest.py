"""The suite's one hook of its own: under pytest-xdist (`-n 2`, the README's command), the
controller fills numba's cache before the workers start (sim_core/warmup.py). Two workers that
meet a cold cache at once each compile the same kernels, and servers started meanwhile miss
their start-up allowance (a cold .ci/run: 'server did not start in 180 s')."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def pytest_configure(config):
    is_controller = not hasattr(config, "workerinput")
    if is_controller and config.getoption("numprocesses", default=None):
        done = subprocess.run([sys.executable, "-m", "sim_core.warmup"], cwd=ROOT, capture_output=True, text=True)
        if done.returncode != 0:  # the tests themselves will show what is wrong
            print(f"warm-up failed:\n{done.stdout}{done.stderr}", file=sys.stderr)
        else:
            print(done.stdout.strip(), file=sys.stderr)
