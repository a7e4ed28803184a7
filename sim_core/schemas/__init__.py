"""One schema per kind of input file, in one place (one module per kind), as pydantic models:
types, units in the key names, ranges, unknown keys refused, finite numbers. The loaders
(sim_core/scenario.py, vehicle.py, machine.py's load_trfcs, studies/sweep_spec.py,
studies/optimize.py) validate through them; ``python run_sim.py schema KIND`` prints a kind's
JSON Schema, and assets/schemas/ holds them for TOML editors (the ``#:schema`` line of each
shipped file; tools/make_schemas.py writes them, a test checks they are up to date).

A new kind is one model module and one line in KINDS.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass


@dataclass(frozen=True)
class Kind:
    name: str
    module: str  # sim_core.schemas.MODULE
    model: str  # the model class in it
    what: str  # one line for --help
    shipped: tuple = ()  # glob patterns (from the project root) of the shipped files of this kind

    def load(self):
        return getattr(importlib.import_module(f"sim_core.schemas.{self.module}"), self.model)


KINDS = {k.name: k for k in (
    Kind("scenario", "scenario", "ScenarioFile", "a scenario (assets/scenarios/)", ("assets/scenarios/*.toml",)),
    Kind("vehicle", "vehicle", "VehicleFile", "a vehicle (assets/vehicles/)", ("assets/vehicles/*.toml",)),
    Kind("trfcs", "control_law", "ControlLawFile", "a control-law design (assets/trfcs.toml)",
         ("assets/trfcs*.toml",)),
    Kind("sweep", "sweep", "SweepFile", "a sweep spec (assets/sweeps/)", ("assets/sweeps/*.toml",)),
    Kind("optimize", "optimize", "OptimizeFile", "an optimization study spec (assets/optimize/)",
         ("assets/optimize/*.toml",)),
)}
ALIASES = {"control-law": "trfcs", "control_law": "trfcs", "optimization": "optimize"}


def kind(name: str) -> Kind:
    name = ALIASES.get(name, name)
    if name not in KINDS:
        raise ValueError(f"schema: unknown kind {name!r} (one of {', '.join(KINDS)}; control-law = trfcs)")
    return KINDS[name]


def _drop_null_defaults(node):
    # an optional key's default None means "not given" (the loader's default applies): TOML has
    # no null, so the schema must not offer one
    if isinstance(node, dict):
        if node.get("default", 0) is None:
            del node["default"]
        for v in node.values():
            _drop_null_defaults(v)
    elif isinstance(node, list):
        for v in node:
            _drop_null_defaults(v)
    return node


def json_schema(name: str) -> dict:
    """The kind's JSON Schema (Draft 2020-12), with its $schema and $id."""
    k = kind(name)
    schema = _drop_null_defaults(k.load().model_json_schema())
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "$id": f"{k.name}.schema.json",
            "title": schema.pop("title", k.model), **schema}
