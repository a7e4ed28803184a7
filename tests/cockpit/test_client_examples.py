"""The examples of docs/client.md run against a live server, and the doc shows each one whole
(the code blocks are the files of docs/examples/, verbatim)."""

import os
import subprocess
import sys

import pytest

from tests.cockpit.helpers import ROOT, TOKEN

EXAMPLES = ROOT / "docs" / "examples"
DOC = ROOT / "docs" / "client.md"


@pytest.mark.parametrize("name", ["instructor_session.py", "what_if.py", "live_plot.py"])
def test_the_doc_shows_the_example_whole(name):
    assert f"```python\n{(EXAMPLES / name).read_text()}```" in DOC.read_text(), f"docs/client.md: {name} differs"


def _run(example, *args):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, str(EXAMPLES / example), *map(str, args)], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


def test_examples_run_against_a_live_server(server, tmp_path):
    url = f"{server.base}/instructor?token={TOKEN}"
    session = _run("instructor_session.py", url)
    assert "TIC refused: altitude_ft:" in session and "TIC refused: latitude_deg:" in session
    assert "DUMP at T = 12" in session, session
    what_if = _run("what_if.py", url).splitlines()
    assert what_if[0].startswith("manual, tdot_cmd +5 degR/s from T = "), what_if
    rows = {line.split()[0]: [float(x) for x in line.split()[2::2]] for line in what_if[1:]}
    assert set(rows) == {"h_ft", "v_fps", "gamma_deg", "T_R", "Tdot_R_s"}
    assert rows["T_R"][2] != 0.0  # the command changed the flight
    png = tmp_path / "live_flight.png"
    plot = _run("live_plot.py", url, png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000, plot
    assert "live frames" in plot
