"""CI cannot pass by skipping: under CI=true a missing browser fails the browser tests, and
.ci/run's install steps stop the script when they fail."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _browser_tests(env_extra: dict, tmp_path) -> subprocess.CompletedProcess:
    env = {**os.environ, **env_extra, "TRFCS_CHROMIUM": str(tmp_path / "no-chromium")}
    # one test is enough: the check is made before any server starts
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           "tests/browser/test_cockpit_pages.py::test_pilot_cannot_press_op"],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)


def test_missing_browser_fails_under_ci(tmp_path):
    r = _browser_tests({"CI": "true"}, tmp_path)
    out = r.stdout + r.stderr
    assert r.returncode == 1, out
    assert "CI=true" in out and "chromium is not installed" in out, out
    assert not re.search(r"\d+ skipped", out), out


def test_missing_browser_skips_outside_ci(tmp_path):
    r = _browser_tests({"CI": ""}, tmp_path)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "skipped" in out and "failed" not in out, out


def test_ci_script_has_no_failure_hiding_lists():
    """Under `set -e` a failure in `a && b` (other than the last command) does not stop the
    script: .ci/run runs each install step on its own line."""
    lines = [ln.split("#", 1)[0] for ln in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert any(ln.strip() == "set -euo pipefail" for ln in lines)
    # (an `if` condition may combine tests: a false one there is meant to be tested, not to stop)
    commands = [ln for ln in lines if not ln.strip().startswith(("if ", "elif ", "while "))]
    offenders = [ln for ln in commands if "&&" in ln or "|| true" in ln]
    assert not offenders, offenders
    assert any("export CI=true" in ln for ln in lines)


def test_ci_runs_the_readmes_test_command():
    """CI runs what the README tells a user to run: the same pytest options (the quick start's
    second command), so that neither can drift from the other."""
    readme = (ROOT / "README.md").read_text()
    quick = re.search(r"pip install -e '\.\[test\]' && \.venv/bin/python -m pytest(.*)", readme)
    assert quick, "README: the quick start's test command"
    readme_opts = quick.group(1).split()
    ci_line = next(ln for ln in (ROOT / ".ci" / "run").read_text().splitlines()
                   if ln.startswith(".venv/bin/python -m pytest"))
    ci_opts = [o for o in ci_line.split()[3:] if o != "-q"]
    assert ci_opts == readme_opts, (ci_opts, readme_opts)
