"""The simulator as a new user installs it: `python -m build`, the wheel installed into a fresh
venv, `trfcs-sim` run from an empty folder outside the checkout (batch, replay, report, serve),
and the wheel's file list against `git ls-files`.

The fresh venv gets the wheel's dependencies from this interpreter's site-packages (a folder of
links to them, minus this project's own install, named by a .pth file) rather than downloading
numba, pyarrow, viser... again: `pip install --no-index` still resolves the wheel's declared
dependencies against it, so a missing one fails the install. Building needs setuptools>=68 in
build's isolated environment (pip's cache, or the index once). Cost on the 2-core CI machine:
build ~5 s, venv + install ~3 s, the kernels' first compile in the new install ~30 s; the whole
module about 2 minutes. `-m "not wheel"` leaves it out."""

from __future__ import annotations

import json
import os
import re
import shutil
import site
import subprocess
import sys
import threading
import time
import tomllib
import zipfile
from pathlib import Path

import httpx
import pytest
import websockets

from tests.cockpit.helpers import free_port, interrupt, run

pytestmark = pytest.mark.wheel

ROOT = Path(__file__).resolve().parents[2]
WALL_FIELDS = ("wall_time_s", "times_real_time")  # the only summary fields that depend on the machine
MAPPED = {"assets/": "sim_core/assets/", "web/": "cockpit/web/"}  # checkout folder -> place in the wheel
OWN = ("trfcs_sim", "__editable__", "sim_core", "cockpit")  # this project's installs: not in the layer


def _env():
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    return env


def _run(args, cwd, timeout=300):
    return subprocess.run([str(a) for a in args], cwd=cwd, env=_env(), capture_output=True, text=True,
                          timeout=timeout)


def _tracked(*folders) -> list[str]:
    out = subprocess.run(["git", "ls-files", *folders], cwd=ROOT, capture_output=True, text=True, check=True)
    return out.stdout.split()


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    dist = tmp_path_factory.mktemp("dist")
    # sdist then wheel from it (build's default): a stale build/ of the checkout cannot leak in
    proc = _run([sys.executable, "-m", "build", "--outdir", dist, ROOT], cwd=ROOT)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    (whl,) = dist.glob("trfcs_sim-*.whl")
    return whl


@pytest.fixture(scope="module")
def venv(wheel, tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("venv")
    env_dir, layer = base / "venv", base / "deps"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", env_dir], check=True)
    layer.mkdir()
    for sp in site.getsitepackages():
        for entry in Path(sp).iterdir():
            if entry.name.startswith(OWN) or entry.suffix == ".pth" or entry.name == "__pycache__":
                continue
            if not (layer / entry.name).exists():
                (layer / entry.name).symlink_to(entry)
    py = env_dir / "bin" / "python"
    purelib = _run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], cwd=base).stdout.strip()
    (Path(purelib) / "_trfcs_test_deps.pth").write_text(f"{layer}\n")
    proc = _run([sys.executable, "-m", "pip", "--python", py, "install", "--no-index", "-q", wheel], cwd=base)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return env_dir


@pytest.fixture(scope="module")
def elsewhere(tmp_path_factory) -> Path:
    """An empty folder outside the checkout, the user's current folder."""
    return tmp_path_factory.mktemp("elsewhere")


def _sim(venv) -> Path:
    return venv / "bin" / "trfcs-sim"


@pytest.fixture(scope="module")
def batches(venv, elsewhere, tmp_path_factory) -> tuple[Path, Path]:
    """`trfcs-sim batch nominal` from the empty folder and `python run_sim.py batch nominal` in
    the checkout, flown at once (one core each)."""
    ours = elsewhere / "OUT"
    theirs = tmp_path_factory.mktemp("checkout") / "OUT"
    # the wheel's run compiles every kernel afresh (its files are not the checkout's, so numba's
    # cache does not serve them): minutes of CPU, niced so that the timing tests the other xdist
    # worker runs meanwhile (tests/cockpit/test_floods.py) see no more load than any test gives
    procs = [subprocess.Popen([str(a) for a in args], cwd=cwd, env=_env(), stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, preexec_fn=lambda n=nice: os.nice(n))
             for args, cwd, nice in (([_sim(venv), "batch", "nominal", "--out", "OUT"], elsewhere, 10),
                                     ([sys.executable, "run_sim.py", "batch", "nominal", "--out", theirs], ROOT, 0))]
    for proc in procs:
        out, _ = proc.communicate(timeout=600)
        assert proc.returncode == 0, out
    return ours, theirs


@pytest.fixture(scope="module")
def wheel_batch(batches) -> Path:
    return batches[0]


@pytest.fixture(scope="module")
def checkout_batch(batches) -> Path:
    return batches[1]


def test_the_wheel_ships_every_asset_and_page_and_all_the_code_and_nothing_else(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    shipped = set()
    for path in _tracked("assets", "web"):
        folder = next(f for f in MAPPED if path.startswith(f))
        shipped.add(MAPPED[folder] + path[len(folder):])
    code = {p for p in _tracked("sim_core", "cockpit") if p.endswith(".py")}
    assert shipped - names == set(), "tracked assets or pages missing from the wheel"
    assert code - names == set(), "tracked modules missing from the wheel (a package not listed in pyproject.toml?)"
    data = {n for n in names if n.startswith(tuple(MAPPED.values()))}
    assert data - shipped == set(), "files in the wheel's assets/pages that git does not track"
    meta = {n for n in names if n.split("/")[0].endswith(".dist-info")}
    assert names - shipped - code - meta == set(), "files in the wheel that are neither code, asset nor page"
    assert not any(n.startswith(("tests/", "runs/", "benchmarks/", "tools/", "docs/")) or "/runs/" in n for n in names)
    assert len(shipped) == len(_tracked("assets", "web")) > 30  # the lists were read (41 files today)


def test_the_installed_simulator_is_the_wheel_not_the_checkout(venv, elsewhere):
    proc = _run([venv / "bin" / "python", "-c",
                 "import sim_core, sim_core.resources as r; print(sim_core.__file__); print(r.ASSETS_DIR); "
                 "print(r.WEB_DIR); print(r.checkout_root())"], cwd=elsewhere)
    assert proc.returncode == 0, proc.stderr
    module, assets, web, root = proc.stdout.split("\n")[:4]
    site_dir = str(venv.resolve())
    assert module.startswith(site_dir) and assets.startswith(site_dir) and web.startswith(site_dir), proc.stdout
    assert root == "None"
    assert str(ROOT) not in proc.stdout


def test_batch_nominal_from_an_empty_folder_gives_the_checkouts_summary_to_the_bit(wheel_batch, checkout_batch, venv):
    def summary(out):
        s = json.loads((out / "summary.json").read_text())
        for key in WALL_FIELDS:
            assert key in s
            del s[key]
        return json.dumps(s, sort_keys=True)  # repr of every float: equal text is equal bits

    assert summary(wheel_batch) == summary(checkout_batch)
    assert (wheel_batch / "telemetry.csv").read_bytes() == (checkout_batch / "telemetry.csv").read_bytes()
    # the journal hashes the packaged files under the same names as the checkout's
    header = [json.loads((d / "journal.jsonl").open().readline()) for d in (wheel_batch, checkout_batch)]
    assert header[0]["assets"] == header[1]["assets"]
    assert set(header[0]["assets"]) == {"assets/vehicles/trfcs_glider.toml", "assets/trfcs.toml",
                                        "assets/profiles/nominal.csv", "assets/atmosphere/us1962.csv"}
    assert all(re.fullmatch(r"[0-9a-f]{64}", h) for h in header[0]["assets"].values())
    assert header[0]["software"]["git_commit"] is None  # not the commit of some repository around the venv
    assert not list(venv.rglob("runs")), "an output went into the installed package"


def test_a_journal_replays_across_the_checkout_and_the_wheel(wheel_batch, checkout_batch, venv, elsewhere):
    by_wheel = _run([_sim(venv), "replay", checkout_batch / "journal.jsonl", "--out", "R_checkout"], cwd=elsewhere)
    by_checkout = _run([sys.executable, "run_sim.py", "replay", wheel_batch / "journal.jsonl",
                        "--out", elsewhere / "R_wheel"], cwd=ROOT)
    for proc in (by_wheel, by_checkout):
        assert proc.returncode == 0, proc.stdout + proc.stderr
        assert proc.stdout.startswith("replay complete:") and "asset files changed" not in proc.stdout, proc.stdout
    assert (elsewhere / "R_checkout" / "telemetry.csv").read_bytes() == (checkout_batch / "telemetry.csv").read_bytes()


def test_report_of_the_batch_folder(wheel_batch, venv, elsewhere):
    proc = _run([_sim(venv), "report", "OUT"], cwd=elsewhere)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (wheel_batch / "report.md").stat().st_size > 0
    assert list(wheel_batch.glob("*.png"))


def test_user_files_named_by_path_beside_the_shipped_ones(venv, elsewhere, wheel_batch):
    """A user's scenario naming a user's vehicle and control law by paths (from the current
    folder), and the shipped guidance profile and atmosphere by name."""
    user = elsewhere / "mine"
    user.mkdir()
    shutil.copy(ROOT / "assets" / "vehicles" / "trfcs_glider.toml", user / "my_glider.toml")
    law = (ROOT / "assets" / "trfcs.toml").read_text()
    (user / "my_law.toml").write_text(law)
    doc = (ROOT / "assets" / "scenarios" / "nominal.toml").read_text()
    doc = doc.replace('file = "trfcs_glider"', 'file = "mine/my_glider.toml"')
    doc = doc.replace('mode = "auto"', 'mode = "auto"\ntrfcs = "mine/my_law.toml"')
    doc = doc.replace("tf_s = 4000.0", "tf_s = 40.0")
    assert tomllib.loads(doc)["control"]["trfcs"] == "mine/my_law.toml"
    (user / "short.toml").write_text(doc)
    proc = _run([_sim(venv), "batch", "mine/short.toml", "--out", "OUT_user"], cwd=elsewhere)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assets = json.loads((elsewhere / "OUT_user" / "journal.jsonl").open().readline())["assets"]
    nominal = json.loads((wheel_batch / "journal.jsonl").open().readline())["assets"]
    assert assets[str((user / "my_glider.toml").resolve())] == nominal["assets/vehicles/trfcs_glider.toml"]
    assert assets[str((user / "my_law.toml").resolve())] == nominal["assets/trfcs.toml"]
    assert assets["assets/profiles/nominal.csv"] == nominal["assets/profiles/nominal.csv"]
    # a name that is neither a file nor a shipped scenario: one clear line, status 2, nothing written
    bad = _run([_sim(venv), "batch", "no_such_scenario", "--out", "OUT_bad"], cwd=elsewhere)
    assert bad.returncode == 2 and bad.stderr.startswith("error: scenario: no file 'no_such_scenario'"), bad.stderr
    assert not (elsewhere / "OUT_bad").exists()


def test_serve_from_an_empty_folder_answers_pages_and_websocket_and_records_there(venv, elsewhere, wheel_batch):
    cwd = elsewhere / "serve_here"
    cwd.mkdir()
    port, token = free_port(), "wheel-test-token-0123"
    proc = subprocess.Popen([str(_sim(venv)), "serve", "--no-browser", "--no-predictor", "--port", str(port),
                             "--viser-port", "-1", "--token", token], cwd=cwd, env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []
    ready = threading.Event()

    def read():
        for line in proc.stdout:
            lines.append(line.rstrip("\n"))
            if line.startswith("ready:"):
                ready.set()

    threading.Thread(target=read, daemon=True).start()
    try:
        deadline = time.monotonic() + 150
        while not ready.is_set() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        assert ready.is_set(), "\n".join(lines)
        base = f"http://127.0.0.1:{port}"
        # the pages themselves, not the server's fallback page for a missing one
        assert httpx.get(base + "/", timeout=10).content == (ROOT / "web" / "index.html").read_bytes()
        assert (httpx.get(base + f"/instructor?token={token}", timeout=10).content
                == (ROOT / "web" / "instructor.html").read_bytes())
        assert httpx.get(base + "/static/js/client.js", timeout=10).content == (ROOT / "web/js/client.js").read_bytes()

        async def talk():
            async with websockets.connect(f"ws://127.0.0.1:{port}/ws?role=instructor&token={token}", max_size=2**22) as ws:
                async def first(pred):  # telemetry and status interleave with the replies
                    while not pred(m := json.loads(await asyncio_wait(ws.recv()))):
                        pass
                    return m

                hello = await first(lambda m: m["type"] == "hello")
                await ws.send(json.dumps({"type": "ping", "id": 7}))
                return hello, await first(lambda m: m.get("id") == 7)

        hello, pong = run(talk())
        assert hello["type"] == "hello" and hello["role"] == "instructor", hello
        assert hello["scenarios"] == sorted(Path(p).stem for p in _tracked("assets/scenarios"))  # found in the wheel
        assert pong["type"] == "pong", pong
        # the live session is recorded under the current folder's runs/, never in the package
        assert any((d / "journal.jsonl").is_file() for d in (cwd / "runs").iterdir())
        assert not list(venv.rglob("runs"))
    finally:
        interrupt(proc)
    assert proc.returncode == 0, "\n".join(lines)


def asyncio_wait(awaitable, timeout=15.0):
    import asyncio

    return asyncio.wait_for(awaitable, timeout)
