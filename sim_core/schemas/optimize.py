"""The optimization study spec (assets/optimize/*.toml, docs/studies.md): the control-law file
the candidates start from, the parameters and their bounds, the cases (a sweep's grid, Monte
Carlo or list of states over a base scenario), the objective and the constraints. What needs the control-law file
itself (a parameter's key is in it, a number or a list, its index in range) and the cases'
scenarios are checked by sim_core/studies/optimize.py, after this."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from sim_core.schemas.base import FileModel, exactly_one, key_pattern, number, required
from sim_core.schemas.sweep import Base, MonteCarlo, States, Values

STATS = ("max", "min", "mean", "spread", "p99")
METRICS = ("rise_ft", "alpha_min_deg", "alpha_max_deg", "pitch_swings", "peak_Ts_R", "peak_nz_g", "peak_qbar_psf",
           "final_rtg_nm", "final_crtg_nm", "miss_nm", "ts_ratio_fixed", "not_ended")
SAMPLERS = ("tpe", "cmaes")

StatMetric = key_pattern(
    rf"^({'|'.join(STATS)})\.({'|'.join(METRICS)})$",
    f"must be STAT.METRIC, STAT one of {', '.join(STATS)}, METRIC one of {', '.join(METRICS)}")
# a control-law key (SECTION.KEY, sections nested as in the file), one element of a list
# (KEY[i]) or the whole list moved by one offset (KEY[+])
ParameterKey = key_pattern(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)+(\[(\d+|\+)\])?$",
                           "must be SECTION.KEY, SECTION.KEY[i] or SECTION.KEY[+]")


class Bounds(FileModel):
    """The box a parameter is searched in (for KEY[+], the offset's)."""

    low: float = required()
    high: float = required()

    @model_validator(mode="after")
    def _ordered(self):
        if not self.low < self.high:
            raise ValueError(f"low must be below high (got {self.low:g} .. {self.high:g})")
        return self


class Constraint(FileModel):
    """An upper (max) or lower (min) bound; a violation counts divided by ``scale`` (default the
    bound's magnitude, or 1 for a zero bound)."""

    max: float = number()
    min: float = number()
    scale: float = number(gt=0.0)

    _one_bound = exactly_one("max", "min", message="give max = X or min = X")


class Objective(FileModel):
    minimize: StatMetric = required(description='"STAT.METRIC", e.g. "mean.miss_nm"')


class Cases(FileModel):
    """The entries each candidate flies: a base scenario and one family, as a sweep's."""

    base: Base = required(description="a scenario name (assets/scenarios/), a path, or an inline scenario table")
    grid: dict[str, Values] = Field(None, description='"SECTION.KEY" = [values] | {start, stop, step | n}')
    monte_carlo: MonteCarlo = None
    states: States = None

    _one_family = exactly_one("grid", "monte_carlo", "states",
                              message="give exactly one of [cases.grid], [cases.monte_carlo] or [[cases.states]]")


class OptimizeFile(FileModel):
    """An optimization study spec: docs/studies.md."""

    title: str = None
    trfcs: str = Field(None, description="the control-law file the candidates start from: a name in assets/ "
                                         "(default trfcs) or a .toml path")
    seed: int = required(ge=0)
    trials: int = required(ge=1, description="the budget")
    sampler: Literal[SAMPLERS] = None
    penalty: float = number(ge=0.0, description="per unit of normalized violation (default 1000)")
    parameters: dict[ParameterKey, Bounds] = Field(..., min_length=1, json_schema_extra={"additionalProperties": False},
                                                   description='"SECTION.KEY" = {low = L, high = H}')
    cases: Cases = required()
    objective: Objective = required()
    constraints: dict[StatMetric, Constraint] = Field(None, json_schema_extra={"additionalProperties": False},
                                                      description='"STAT.METRIC" = {max = X} | {min = X}')
