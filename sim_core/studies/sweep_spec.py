"""A sweep spec (TOML, see docs/studies.md and assets/sweeps/) parsed into its runs.

A spec is a base scenario plus one kind:

- ``footprint``: bank angle and/or alpha swept with the attitude held (control mode fixed) -
  Howe's repetitive-operation footprint (seed 000, Figures 8-9);
- ``grid``: the Cartesian product of value lists, one list per scenario key
  (``"initial.flight_path_deg" = [...]``);
- ``monte_carlo``: N runs whose dispersed keys are drawn, all up front, from
  ``numpy.random.default_rng(seed)`` (normal ``sigma`` or uniform ``half_width`` about the
  base value, or about ``mean`` when given);
- ``states``: a list of runs, each a table of the keys it changes from the base
  (``[[states]]`` with ``"initial.flight_path_deg" = -1.8``, ...): states that no rectangle of
  values holds (the corridor's reachable ones, its corners), each named by its own values.

The file is checked against its schema (sim_core/schemas/sweep.py), then every run's scenario
document is built and validated (``scenario_from_dict``) before anything flies, so a bad spec
refuses at once and writes nothing.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sim_core.resources import SWEEPS_DIR
from sim_core.scenario import (ScenarioError, naming_file, read_toml, resolve_scenario_path, resolve_toml_path,
                               scenario_from_dict)
from sim_core.schemas.base import validate
from sim_core.schemas.sweep import KINDS, MAX_RUNS, SweepFile
from sim_core.studies.sweep_results import OUTPUT_COLUMNS

class SweepError(ValueError):
    """A spec that cannot be swept; the message names the key and the reason."""


@dataclass
class Run:
    run_id: int
    inputs: dict  # column name -> value (the swept keys)
    doc: dict  # the full scenario document of this run
    scenario: object = None  # doc validated (sim_core.scenario.Scenario): what the workers fly


@dataclass
class SweepSpec:
    name: str
    kind: str
    model: str
    save_telemetry: bool
    input_columns: tuple
    runs: list = field(default_factory=list)
    fingerprint: str = ""

    @property
    def columns(self):
        return ("run_id",) + tuple(self.input_columns) + OUTPUT_COLUMNS


# ------------------------------------------------------------------------------------------------
# Spec parsing: everything is checked before a single run flies
# ------------------------------------------------------------------------------------------------

def _values(value):
    """The values of a list or a range {start, stop, step | n} (stop included), as validated and
    bounded by the spec's schema (sim_core/schemas/sweep.py)."""
    if isinstance(value, list):
        return [float(v) for v in value]
    if value.n is not None:
        return [float(v) for v in np.linspace(value.start, value.stop, value.n)]
    return [value.start + i * value.step for i in range(value.count())]


def _split_key(where, dotted):
    parts = dotted.split(".")
    if len(parts) != 2 or not all(parts):
        raise SweepError(f"{where}: key {dotted!r} must be SECTION.KEY, e.g. \"initial.flight_path_deg\"")
    return parts


def _get(doc, dotted):
    section, key = dotted.split(".")
    return doc.get(section, {}).get(key)


def _set(doc, dotted, value):
    section, key = dotted.split(".")
    table = doc.setdefault(section, {})
    if not isinstance(table, dict):
        raise SweepError(f"{dotted}: [{section}] of the base scenario is not a table")
    table[key] = value


def _load_base(spec_doc, spec_dir):
    base = spec_doc.get("base")
    if base is None:
        raise SweepError("base: missing (a scenario name, a path, or an inline table)")
    if isinstance(base, str):
        path = Path(base)
        if not path.is_absolute() and spec_dir is not None and (spec_dir / path).is_file():
            path = spec_dir / path
        try:
            path = resolve_scenario_path(path if path.is_file() else base)
        except ScenarioError:
            raise SweepError(f"base: no scenario {base!r} (a file, or a name in assets/scenarios/)") from None
        try:
            doc = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise SweepError(f"base: {path.name} is not valid TOML: {exc}") from None
        return doc, path.stem
    if isinstance(base, dict):
        return copy.deepcopy(base), str(base.get("title", "inline"))
    raise SweepError(f"base: must be a scenario name or an inline table (got {base!r})")


# what a scenario without a [dispersion] key flies (sim_core/scenario.py's defaults)
_DISPERSION_DEFAULTS = {"dispersion.density_scale": 1.0, "dispersion.cl_scale": 1.0, "dispersion.cd_scale": 1.0,
                        "dispersion.tdot_sensor_bias_R_s": 0.0}


def _base_value(base, dotted):
    """The value the base scenario flies for a key: its own, or the dispersions' default (None)."""
    value = _get(base, dotted)
    return _DISPERSION_DEFAULTS.get(dotted) if value is None else value


def _set_inputs(doc, inputs):
    for dotted, value in inputs.items():
        _set(doc, dotted, value)


def _footprint_runs(table, base):
    if table.bank_deg is None and table.alpha_deg is None:
        raise SweepError("footprint: give bank_deg and/or alpha_deg")
    ini = base.get("initial", {})
    banks = _values(table.bank_deg) if table.bank_deg is not None else [float(ini.get("bank_deg", 0.0))]
    alphas = _values(table.alpha_deg) if table.alpha_deg is not None else [float(ini.get("alpha_deg", 0.0))]
    if len(alphas) * len(banks) > MAX_RUNS:
        raise SweepError(f"footprint: {len(alphas) * len(banks):,} runs; at most {MAX_RUNS:,}")
    columns = ("alpha_deg", "bank_deg")
    combos = [{"alpha_deg": a, "bank_deg": b} for a in alphas for b in banks]

    def apply(doc, inputs):
        # the 3dof model holds [initial]'s attitude; the hybrid's fixed mode holds [control]'s
        for key in columns:
            _set(doc, f"initial.{key}", inputs[key])
            _set(doc, f"control.{key}", inputs[key])
        _set(doc, "control.mode", "fixed")

    return columns, combos, apply


def _grid_runs(table, base):
    if not table:
        raise SweepError("grid: give at least one \"SECTION.KEY\" = [values]")
    lists = {}
    for dotted, value in table.items():
        _split_key(f"grid.{dotted}", dotted)
        lists[dotted] = _values(value)
    if math.prod(len(v) for v in lists.values()) > MAX_RUNS:
        raise SweepError(f"grid: {math.prod(len(v) for v in lists.values()):,} runs; at most {MAX_RUNS:,}")
    columns = tuple(lists)
    combos = [dict(zip(columns, values)) for values in itertools.product(*lists.values())]

    return columns, combos, _set_inputs


def _monte_carlo_runs(table, base):
    n, seed = table.n, table.seed
    laws = []
    for dotted, law in table.dispersions.items():
        where = f"monte_carlo.dispersions.\"{dotted}\""
        _split_key(where, dotted)
        kind = "normal" if law.sigma is not None else "uniform"
        width = law.sigma if kind == "normal" else law.half_width
        if law.mean is not None:
            mean = law.mean
        else:
            mean = _base_value(base, dotted)
            if mean is None:
                raise SweepError(f"{where}: the base scenario has no {dotted}; give mean")
        if isinstance(mean, bool) or not isinstance(mean, (int, float)):
            raise SweepError(f"{where}.mean: must be a number (got {mean!r})")
        laws.append((dotted, kind, float(mean), float(width)))
    # all draws up front, in the spec's key order: run i's values never depend on scheduling
    rng = np.random.default_rng(seed)
    draws = np.empty((n, len(laws)))
    for j, (_, kind, mean, width) in enumerate(laws):
        draws[:, j] = mean + (rng.standard_normal(n) * width if kind == "normal" else rng.uniform(-width, width, n))
    columns = tuple(d for d, *_ in laws)
    combos = [{columns[j]: float(draws[i, j]) for j in range(len(columns))} for i in range(n)]

    return columns, combos, _set_inputs


def _states_runs(table, base):
    columns = []
    for i, state in enumerate(table):
        for dotted in state:
            _split_key(f"states[{i}].\"{dotted}\"", dotted)
            if dotted not in columns:
                columns.append(dotted)
    combos = []
    for i, state in enumerate(table):
        inputs = {}
        for dotted in columns:
            if dotted in state:
                inputs[dotted] = float(state[dotted])
                continue
            # a key another state changes: this one keeps the base's value, which its row shows
            value = _base_value(base, dotted)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise SweepError(f"states[{i}]: no \"{dotted}\" (the base scenario has none to keep); give it")
            inputs[dotted] = float(value)
        combos.append(inputs)

    return tuple(columns), combos, _set_inputs


_KIND_BUILDERS = {"footprint": _footprint_runs, "grid": _grid_runs, "monte_carlo": _monte_carlo_runs,
                  "states": _states_runs}


def spec_from_dict(spec_doc: dict, name="sweep", spec_dir: Path | None = None) -> SweepSpec:
    """Parse and validate a sweep spec: every run's scenario is checked here."""
    if not isinstance(spec_doc, dict):
        raise SweepError("spec: must be a TOML table")
    f, errors = validate(SweepFile, spec_doc)
    if errors:
        raise SweepError("\n".join(errors))
    kind = f.kind
    others = [k for k in KINDS if k != kind and k in spec_doc]
    if others:
        raise SweepError(f"[{others[0]}]: this spec is of kind {kind!r}; remove [{others[0]}]")
    table = getattr(f, kind)
    if table is None:
        raise SweepError(f"[{kind}]: section missing")
    model = f.model or "3dof"
    save = bool(f.save_telemetry)
    base, base_name = _load_base(spec_doc, spec_dir)
    if not isinstance(base, dict):
        raise SweepError("base: must be a table")
    base.setdefault("run", {})
    if not isinstance(base["run"], dict):
        raise SweepError("base: [run] must be a table")
    base["run"]["model"] = model
    if model == "3dof" and kind != "footprint" and isinstance(base.get("control"), dict):
        if base["control"].get("mode", "auto") != "fixed":
            # a closed-loop base flown digital-only: hold its initial attitude
            base["control"] = {"mode": "fixed"}
    columns, combos, apply = _KIND_BUILDERS[kind](table, base)
    runs, errors = [], []
    for i, inputs in enumerate(combos):
        doc = copy.deepcopy(base)
        apply(doc, inputs)
        doc["title"] = f"{spec_doc.get('title', name)}_{i:05d}"
        try:
            scenario = scenario_from_dict(doc, name=doc["title"])
        except (ScenarioError, ValueError) as exc:
            first = str(exc).splitlines()[0]
            errors.append(f"run {i} ({', '.join(f'{k} = {v:g}' for k, v in inputs.items())}): {first}")
            if len(errors) >= 5:
                break
            continue
        runs.append(Run(i, inputs, doc, scenario))
    if errors:
        raise SweepError("\n".join(errors))
    fingerprint = hashlib.sha256(json.dumps(
        {"kind": kind, "model": model, "runs": [r.doc for r in runs]}, sort_keys=True, default=str
    ).encode()).hexdigest()[:16]
    return SweepSpec(name=str(spec_doc.get("title", name)), kind=kind, model=model, save_telemetry=save,
                     input_columns=columns, runs=runs, fingerprint=fingerprint)


def resolve_spec_path(path_or_name) -> Path:
    return resolve_toml_path(path_or_name, SWEEPS_DIR, SweepError, "spec", " (a path, or a name in assets/sweeps/)")


def load_spec(path_or_name) -> SweepSpec:
    path = resolve_spec_path(path_or_name)
    doc = read_toml(path, "sweep spec", SweepError)
    try:
        return spec_from_dict(doc, name=path.stem, spec_dir=path.parent)
    except SweepError as exc:
        raise SweepError("\n".join(naming_file(exc, "sweep spec", path))) from None
