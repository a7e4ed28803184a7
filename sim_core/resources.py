"""Where the shipped files are: scenarios, vehicles, control laws, guidance profiles, sweep specs,
the atmosphere table (``assets/``) and the cockpit's pages (``web/``). The one module that knows;
the rest asks it.

Two places, one rule:
- run from a checkout (``sim_core/`` beside ``pyproject.toml`` and ``assets/``, as with
  ``python run_sim.py`` or the editable install), the checkout's own ``assets/`` and ``web/``;
  checked first so that a worktree reads its own files even when another checkout is installed
  editable in the same interpreter;
- installed from the wheel, the package data ``sim_core/assets/`` and ``cockpit/web/``
  (pyproject.toml maps the two top-level folders onto those packages), found through
  ``importlib.resources``.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

ASSET_KEY_PREFIX = "assets/"  # the journal's name of a shipped asset, from a checkout or the wheel


def checkout_root() -> Path | None:
    """The checkout this code runs from, or None when it runs from an installed package."""
    root = Path(__file__).resolve().parents[1]
    return root if (root / "pyproject.toml").is_file() and (root / "assets").is_dir() else None


def _shipped(package: str, folder: str) -> Path:
    root = checkout_root()
    if root is not None:
        return root / folder
    where = resources.files(package) / folder
    if not isinstance(where, Path):  # a zip import: the loaders need real files (a wheel is unpacked)
        raise RuntimeError(f"{package}/{folder}: the package data is not on the file system ({where!r})")
    return where.resolve()


ASSETS_DIR = _shipped("sim_core", "assets")
WEB_DIR = _shipped("cockpit", "web")
SCENARIOS_DIR = ASSETS_DIR / "scenarios"
VEHICLE_DIR = ASSETS_DIR / "vehicles"
PROFILES_DIR = ASSETS_DIR / "profiles"
SWEEPS_DIR = ASSETS_DIR / "sweeps"
ATMOSPHERE_TABLE_PATH = ASSETS_DIR / "atmosphere" / "us1962.csv"


def asset_key(path) -> str:
    """The name the journal records a file under: ``assets/<its path in assets>`` for a shipped
    file (the same name from a checkout and from the wheel, so a journal replays in either), the
    absolute path for a user's file."""
    path = Path(path).resolve()
    try:
        return ASSET_KEY_PREFIX + path.relative_to(ASSETS_DIR).as_posix()
    except ValueError:
        return str(path)
