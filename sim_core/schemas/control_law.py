"""The control-law file (assets/trfcs.toml, docs/trfcs_design.md): the TRFCS's gains, filters,
limits and schedule. Each gain names the analog parameter it sets and how its unit converts
(``param(INDEX, CONVERT, bounds)``), so a new key is one line here (and its index in
sim_core/analog/params.py): the loader (sim_core.machine.load_trfcs) sets every declared one."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Callable

from pydantic import Field, model_validator

from sim_core.analog import params as A
from sim_core.schemas.base import FileModel, required
from sim_core.units import FT_PER_NM

MAX_SCHEDULE_POINTS = 16  # the schedule is one function-generator curve


def deg(value):
    return math.radians(value)


def per_nm(value):
    return value / FT_PER_NM


def deg_per_nm(value):
    return math.radians(value) / FT_PER_NM


def nm(value):
    return value * FT_PER_NM


@dataclass(frozen=True)
class To:
    """Where a key goes: the analog parameter index, and the conversion from the key's unit."""

    index: int
    convert: Callable | None = None

    def __call__(self, value):
        return value if self.convert is None else self.convert(value)


def param(index, convert=None, default=..., **bounds):
    """A key that sets analog parameter ``index`` (after ``convert``): required unless ``default``."""
    field = Field(default, **bounds)
    field.metadata.append(To(index, convert))
    return field


# the range bank's reversal deadband where the file gives none (nm of cross-range error)
RANGE_BANK_DEADBAND_NM = 5.0


class Schedule(FileModel):
    """alpha reference and limits against relative velocity, with two gain scales (default 1) and
    the skip path's lead over the first pull-out (s, default 0), the skip bank's scale and the
    pull-out's hdot term's scale (default 0), the cross-range gain's scale (default 1), and the
    down-range loop's scale on its long side (default: the guidance scale)."""

    v_fps: list[float] = Field(..., min_length=2, max_length=MAX_SCHEDULE_POINTS)
    alpha_ref: list[float] = Field(..., min_length=2, max_length=MAX_SCHEDULE_POINTS)
    alpha_min: list[float] = Field(..., min_length=2, max_length=MAX_SCHEDULE_POINTS)
    alpha_max: list[float] = Field(..., min_length=2, max_length=MAX_SCHEDULE_POINTS)
    slow_gain_scale: list[float] = Field(None, min_length=2, max_length=MAX_SCHEDULE_POINTS)
    guidance_gain_scale: list[float] = Field(None, min_length=2, max_length=MAX_SCHEDULE_POINTS)
    skip_lead_s: list[float] = Field(None, min_length=2, max_length=MAX_SCHEDULE_POINTS)  # default 0: no lead
    skip_bank_scale: list[float] = Field(None, min_length=2, max_length=MAX_SCHEDULE_POINTS)  # default 0: no skip bank
    hdot_gain_scale: list[float] = Field(None, min_length=2, max_length=MAX_SCHEDULE_POINTS)  # default 0: no hdot term
    # the cross-range gain's scale (guidance.k_cr_deg_per_nm x this), default 1; never negative (a
    # negative gain banks away from the target)
    cross_range_gain_scale: list[Annotated[float, Field(ge=0.0)]] = Field(None, min_length=2,
                                                                         max_length=MAX_SCHEDULE_POINTS)
    # the down-range loop's scale when the vehicle is long of the profile (DR_E < 0, the bias raises
    # alpha); default: guidance_gain_scale, which then serves both sides
    guidance_long_gain_scale: list[float] = Field(None, min_length=2, max_length=MAX_SCHEDULE_POINTS)
    # the range bank's scale (guidance.k_mu_range_deg_per_nm x this), default 0: no range bank
    range_bank_scale: list[Annotated[float, Field(ge=0.0)]] = Field(None, min_length=2, max_length=MAX_SCHEDULE_POINTS)
    # the cross-range error (nm) the range bank may open on its side before it reverses, default 5
    range_bank_deadband_nm: list[Annotated[float, Field(ge=0.0)]] = Field(None, min_length=2,
                                                                         max_length=MAX_SCHEDULE_POINTS)
    # how far long of the nominal's profile (nm) both down-range loops aim, default 0
    profile_reserve_nm: list[Annotated[float, Field(ge=0.0)]] = Field(None, min_length=2,
                                                                        max_length=MAX_SCHEDULE_POINTS)

    # the range bank's predicted part's scale (guidance.range_bank_predictive x this), default
    # range_bank_scale: the prediction is a ratio, well conditioned where DR_E in nm is not
    range_bank_predicted_scale: list[Annotated[float, Field(ge=0.0)]] = Field(None, min_length=2,
                                                                             max_length=MAX_SCHEDULE_POINTS)

    # the down-range loop's alpha authority: its bias (R/s) acts on alpha through the slow path's
    # gain x this, default slow_gain_scale (the skip damper's scale: one schedule for both before the
    # ninth session); apart, the damper can be cut where it rings without taking the guidance's
    # authority with it
    guidance_alpha_scale: list[Annotated[float, Field(ge=0.0)]] = Field(None, min_length=2,
                                                                       max_length=MAX_SCHEDULE_POINTS)

    @model_validator(mode="after")
    def _one_point_per_velocity(self):
        n = len(self.v_fps)
        for key in ("alpha_ref", "alpha_min", "alpha_max", "slow_gain_scale", "guidance_gain_scale", "skip_lead_s",
                    "skip_bank_scale", "hdot_gain_scale", "cross_range_gain_scale", "guidance_long_gain_scale",
                    "range_bank_scale", "range_bank_deadband_nm", "profile_reserve_nm", "range_bank_predicted_scale",
                    "guidance_alpha_scale"):
            values = getattr(self, key)
            if values is not None and len(values) != n:
                raise ValueError(f"{key} has {len(values)} points, v_fps {n}")
        if any(b <= a for a, b in zip(self.v_fps, self.v_fps[1:])):
            raise ValueError("v_fps must increase")
        return self


class Pitch(FileModel):
    k_alpha_tdot_deg_per_R_s: float = param(A.AP_K_ALPHA_TDOT, deg)
    tdot_filter_tau_s: float = param(A.AP_TAU_TDOT_S, gt=0.0)
    k_alpha_tdot_slow_deg_per_R_s: float = param(A.AP_K_ALPHA_TDOT_SLOW, deg)
    tdot_slow_filter_tau_s: float = param(A.AP_TAU_TDOT_SLOW_S, gt=0.0)
    skip_lead_filter_tau_s: float = param(A.AP_TAU_TDOT_LEAD_S, default=1.0, gt=0.0)
    k_alpha_q_deg_per_dps: float = param(A.AP_K_ALPHA_Q, default=0.0)
    k_alpha_hdot_deg_per_fps: float = param(A.AP_K_ALPHA_HDOT, deg, default=0.0, ge=0.0)
    ld_ref: float = param(A.AP_LD_REF, gt=0.0)
    vc_fps: float = param(A.AP_VC_FPS, gt=0.0)
    nz_limit_g: float = param(A.AP_NZ_LIMIT_G, gt=0.0)
    k_nz_deg_per_g: float = param(A.AP_K_NZ, deg)
    qbar_limit_psf: float = param(A.AP_QBAR_LIMIT_PSF, ge=0.0)
    k_qbar_deg_per_psf: float = param(A.AP_K_QBAR, deg)
    schedule: Schedule = required()


class Guidance(FileModel):
    k_dr_R_s_per_nm: float = param(A.AP_K_DR, per_nm)
    tdot_bias_max_R_s: float = param(A.AP_TDOT_BIAS_MAX, ge=0.0)
    k_cr_deg_per_nm: float = param(A.AP_K_CR, deg_per_nm)
    mu_max_deg: float = param(A.AP_MU_MAX, deg, ge=0.0, le=180.0)
    k_mu_tdot_deg_per_R_s: float = param(A.AP_K_MU_TDOT, deg)
    mu_min_limit_deg: float = param(A.AP_MU_MIN_LIMIT, deg, ge=0.0, le=180.0)
    k_mu_skip_deg_per_R_s: float = param(A.AP_K_MU_SKIP, deg, default=0.0, ge=0.0)
    k_mu_skip_hdot_deg_per_fps: float = param(A.AP_K_MU_SKIP_HDOT, deg, default=0.0, ge=0.0)
    skip_bank_sink_fps: float = param(A.AP_SKIP_SINK_FPS, default=0.0, ge=0.0)  # the climb term from this sink rate
    skip_bank_side_nm: float = param(A.AP_SKIP_SIDE_FT, nm, default=0.0, ge=0.0)  # 0: the skip bank keeps its side
    ts_guidance_limit_R: float = param(A.AP_TS_GUIDANCE_LIMIT_R, gt=0.0)
    ts_guidance_fade_R: float = param(A.AP_TS_GUIDANCE_FADE_R, default=100.0, gt=0.0)  # the fade's width below it
    # the same fade below pitch.qbar_limit_psf (0: none)
    qbar_guidance_fade_psf: float = param(A.AP_QBAR_GUIDANCE_FADE_PSF, default=0.0, ge=0.0)
    # the range bank: bank per nm long of the profile, x pitch.schedule.range_bank_scale (0: none)
    k_mu_range_deg_per_nm: float = param(A.AP_K_MU_RANGE, deg_per_nm, default=0.0, ge=0.0)
    # ... and its integral: bank per nm long per s, x the same schedule (0: none)
    k_mu_range_i_deg_per_nm_s: float = param(A.AP_K_MU_RANGE_I, deg_per_nm, default=0.0, ge=0.0)
    # ... at most this bank (inside mu_max and f3's authority)
    range_bank_max_deg: float = param(A.AP_RANGE_BANK_MAX, deg, default=60.0, ge=0.0, le=90.0)
    # ... and no more than an equilibrium glide banks at this load factor (0: no such limit)
    range_bank_nz_g: float = param(A.AP_RANGE_BANK_NZ_G, default=0.0, ge=0.0)
    # ... that load factor x (L/D estimate)^this for a vehicle of more L/D than its tables (it flies
    # the nominal's glide at ld_ratio g, and its energy errors need a bank beyond that)
    range_bank_nz_ld_exponent: float = param(A.AP_RANGE_BANK_NZ_LD_EXP, default=1.0, ge=0.0, le=4.0)
    # ... and a predicted part: x the bank whose equilibrium glide, at the L/D estimate, flies the
    # range to go (0: none) ...
    range_bank_predictive: float = param(A.AP_RANGE_BANK_PREDICT, default=0.0, ge=0.0, le=2.0)
    # ... faded out as the profile's range to go falls from twice this to this (the ratio's ill-conditioned end)
    range_bank_predict_min_nm: float = param(A.AP_RANGE_BANK_PREDICT_MIN_FT, nm, default=30.0, gt=0.0)
    # ... and its share beyond range_bank_scale's (schedule range_bank_predicted_scale) waits for
    # the first pull-out: none at this sink rate and more, whole from half of it (0: never waits)
    range_bank_predict_sink_fps: float = param(A.AP_RANGE_BANK_PREDICT_SINK_FPS, default=0.0, ge=0.0, le=2000.0)
    # the schedule's profile_reserve_nm is for a vehicle of less L/D than its tables: whole at an L/D
    # estimate this far under 1, none at 1 and over (0: whole for every vehicle)
    profile_reserve_ld_span: float = param(A.AP_RESERVE_LD_SPAN, default=0.0, ge=0.0, le=1.0)
    # the L/D estimate (measured over the tables' L/D): its filter's time constant ...
    ld_estimate_tau_s: float = param(A.AP_LD_EST_TAU_S, default=20.0, gt=0.0)
    # ... and the dynamic pressure below which it holds (the accelerations resolve no ratio there)
    ld_estimate_qbar_min_psf: float = param(A.AP_LD_EST_QBAR_MIN_PSF, default=2.0, ge=0.0)


class Lateral(FileModel):
    k1: float = param(A.AP_K1)
    k2: float = param(A.AP_K2)
    k3: float = param(A.AP_K3)
    k4: float = param(A.AP_K4)
    k_dtdot_deg_per_R_s: float = param(A.AP_K_DTDOT, deg)
    dtdot_filter_tau_s: float = param(A.AP_TAU_DTDOT_S, gt=0.0)
    bank_rate_max_deg_s: float = param(A.AP_MU_RATE_MAX, deg, gt=0.0)
    bank_command_tau_s: float = param(A.AP_MU_CMD_TAU_S, gt=0.0)


class Actuators(FileModel):
    tau_s: float = param(A.AP_ACTUATOR_TAU_S, gt=0.0)


class Jets(FileModel):
    qbar_max_psf: float = param(A.AP_JET_QBAR_MAX_PSF, ge=0.0)
    pitch_qbar_max_psf: float = param(A.AP_JET_PITCH_QBAR_MAX_PSF, ge=0.0)
    deadzone_deg: float = param(A.AP_JET_DEADZONE, deg, ge=0.0)
    full_duty_deg: float = param(A.AP_JET_FULL, deg, gt=0.0)
    rate_tau_s: float = param(A.AP_JET_RATE_TAU_S, ge=0.0)
    pwm_period_s: float = required(gt=0.0)  # the machine's PWM period, not an analog parameter


class ControlLawFile(FileModel):
    """A TRFCS design: docs/trfcs_design.md."""

    pitch: Pitch = required()
    guidance: Guidance = required()
    lateral: Lateral = required()
    actuators: Actuators = required()
    jets: Jets = required()


def analog_parameters(law: ControlLawFile) -> dict:
    """{analog parameter index: value in the machine's unit} of every key that sets one."""
    out = {}
    for section_name in type(law).model_fields:
        section = getattr(law, section_name)
        for name, info in type(section).model_fields.items():
            for meta in info.metadata:
                if isinstance(meta, To):
                    out[meta.index] = meta(getattr(section, name))
    return out

