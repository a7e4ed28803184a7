"""Every verb after the quick start's base install (`pip install -e .`, no extras): it works, or
says in one line which extra to install (exit 2, nothing written), never a traceback.

The base install is simulated in this interpreter: a sitecustomize on PYTHONPATH makes the
packages only the extras bring (pyproject.toml's optional-dependencies) unimportable. Cost: a
short 3dof batch, its report and two refusals, each a fresh interpreter; ~15 s on a quiet box."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from tests.short_scenario import BASE_TOML

ROOT = Path(__file__).resolve().parents[2]


def _extras_only():
    """The packages pyproject.toml's extras add to the base dependencies (import names)."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]

    def names(specs):
        return {s.split("[")[0].split(">")[0].split("=")[0].split("<")[0].strip().lower() for s in specs}

    base = names(project["dependencies"])
    extra = set().union(*(names(v) for v in project["optional-dependencies"].values())) - base
    # import names that differ from the distribution's; dask[distributed] brings "distributed"
    return sorted({"distributed" if n == "dask" else n for n in extra} | ({"dask"} if "dask" in extra else set()))


SITECUSTOMIZE = """
import sys
BLOCKED = set({blocked!r})


class _Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
        return None


sys.meta_path.insert(0, _Block())
"""


@pytest.fixture(scope="module")
def base_only(tmp_path_factory):
    folder = tmp_path_factory.mktemp("base_only")
    blocked = _extras_only()
    assert {"optuna", "dask", "distributed", "pandas", "pytest", "jsonschema"} <= set(blocked), blocked
    assert "matplotlib" not in blocked and "tqdm" not in blocked  # reports and progress bars: base
    (folder / "sitecustomize.py").write_text(SITECUSTOMIZE.format(blocked=blocked))
    return folder


def _sim(base_only, cwd, *args):
    env = dict(os.environ, PYTHONPATH=str(base_only))
    return subprocess.run([sys.executable, str(ROOT / "run_sim.py"), *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_the_blocker_blocks(base_only, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(base_only))
    proc = subprocess.run([sys.executable, "-c", "import optuna"], env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1 and "No module named 'optuna'" in proc.stderr


def test_batch_report_and_schema_work(base_only, tmp_path):
    scenario = tmp_path / "short.toml"
    scenario.write_text(BASE_TOML)
    proc = _sim(base_only, tmp_path, "batch", scenario, "--out", "run")
    assert proc.returncode == 0, proc.stderr
    proc = _sim(base_only, tmp_path, "report", "run")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "run" / "report.md").is_file() and list((tmp_path / "run").glob("*.png"))
    proc = _sim(base_only, tmp_path, "schema", "optimize")
    assert proc.returncode == 0 and proc.stdout.startswith("{"), proc.stderr


@pytest.mark.parametrize("args, extra", [
    (("optimize", "corridor", "--out", "OUT"), "optimize"),
    (("sweep", "footprint_nominal", "--out", "OUT", "--scheduler", "tcp://127.0.0.1:9"), "dask"),
], ids=["optimize", "sweep-scheduler"])
def test_a_verb_needing_an_extra_says_which_in_one_line_and_writes_nothing(base_only, tmp_path, args, extra):
    proc = _sim(base_only, tmp_path, *args)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: ") and f".[{extra}]" in lines[0], lines[0]
    assert not (tmp_path / "OUT").exists()
