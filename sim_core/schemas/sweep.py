"""The sweep spec (assets/sweeps/*.toml, docs/studies.md): a base scenario and one kind of
family (footprint, grid, Monte Carlo, a list of states). Every value list is bounded: a range of ``stop = inf`` or
a ``(stop - start) / step`` of billions is refused here, before any list is built. The runs'
scenarios are checked by the scenario schema, run by run, in sim_core/studies/sweep.py."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Union

from pydantic import Discriminator, Field, Tag, model_validator

from sim_core.schemas.base import FileModel, exactly_one, number, required

KINDS = ("footprint", "grid", "monte_carlo", "states")
MODELS = ("3dof", "hybrid")
MAX_VALUES = 100_000  # values of one swept key
MAX_RUNS = 1_000_000  # runs of one spec


class Range(FileModel):
    """start to stop (included) by step, or n values evenly spaced."""

    start: float = required()
    stop: float = required()
    step: float = number(gt=0.0)
    n: int = Field(None, ge=1, le=MAX_VALUES)

    @model_validator(mode="after")
    def _bounded(self):
        if (self.step is None) == (self.n is None):
            raise ValueError("give step or n")
        if self.step is not None:
            if self.stop < self.start:
                raise ValueError("stop must be >= start")
            count = (self.stop - self.start) / self.step + 1
            if not math.isfinite(count) or count > MAX_VALUES:
                raise ValueError(f"(stop - start) / step gives {count:.3g} values; at most {MAX_VALUES}")
        return self

    def count(self) -> int:
        if self.n is not None:
            return self.n
        return int(math.floor((self.stop - self.start) / self.step + 1e-9)) + 1


def _tag_by_type(tags: dict):
    """A union's branch chosen by the TOML value's type (so a wrong value gets one error, the
    chosen branch's, not one per branch); None: no branch, the union's own error."""
    def tag(value):
        return next((name for kind, name in tags.items() if isinstance(value, kind)), None)
    return tag


Values = Annotated[
    Union[Annotated[list[float], Field(min_length=1, max_length=MAX_VALUES), Tag("list")],
          Annotated[Range, Tag("range")]],
    Discriminator(_tag_by_type({list: "list", dict: "range"}), custom_error_type="values_type",
                  custom_error_message="must be a list of numbers or a table {start, stop, step | n}"),
]


class Footprint(FileModel):
    """Bank and/or alpha held through each run (control mode fixed)."""

    bank_deg: Values = None
    alpha_deg: Values = None


class Law(FileModel):
    """Normal (sigma) or uniform (half_width) about mean (default: the base scenario's value)."""

    sigma: float = number(ge=0.0)
    half_width: float = number(ge=0.0)
    mean: float = number()

    _one_width = exactly_one("sigma", "half_width", message="give sigma (normal) or half_width (uniform)")


class MonteCarlo(FileModel):
    n: int = required(ge=1, le=MAX_RUNS)
    seed: int = required(ge=0)
    dispersions: dict[str, Law] = Field(..., min_length=1, description='"SECTION.KEY" = {sigma = S} | {half_width = W}')


# one run of a ``states`` family: "SECTION.KEY" = number, the keys the base's value is changed for
# (a key left out keeps the base's value; an empty table flies the base itself)
State = dict[str, float]
States = Annotated[list[State], Field(min_length=1, max_length=MAX_RUNS,
                                      description='[[states]] tables of "SECTION.KEY" = number, one per run')]


Base = Annotated[
    Union[Annotated[str, Tag("name")], Annotated[dict[str, Any], Tag("table")]],
    Discriminator(_tag_by_type({str: "name", dict: "table"}), custom_error_type="base_type",
                  custom_error_message="must be a scenario name, a path, or an inline scenario table"),
]


class SweepFile(FileModel):
    """A sweep spec: docs/studies.md."""

    title: str = None
    base: Base = required(description="a scenario name (assets/scenarios/), a path, or an inline scenario table")
    kind: Literal[KINDS] = required()
    model: Literal[MODELS] = None
    save_telemetry: bool = None
    footprint: Footprint = None
    grid: dict[str, Values] = Field(None, description='"SECTION.KEY" = [values] | {start, stop, step | n}')
    monte_carlo: MonteCarlo = None
    states: States = None
