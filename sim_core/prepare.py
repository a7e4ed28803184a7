"""Turns a validated Scenario into the arrays the kernels run on: parameters, initial state,
held inputs and the tables (atmosphere, aerodynamics, guidance profile). Done once per run."""

from __future__ import annotations

import functools
import math
import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from sim_core.digital import state as S
from sim_core.digital.atmosphere import ATM_EXPONENTIAL, ATM_NONE, ATM_US1962, load_us1962_table
from sim_core.digital.earth import radius_from_seed_altitude_ft
from sim_core.digital.heating import DEFAULT_EMISSIVITY, SEED_RADIATIVE_EXPONENT, SEED_RADIATIVE_K, SUTTON_GRAVES_BTU
from sim_core.scenario import PROFILES_DIR, InitialConditions, Scenario
from sim_core.vehicle import Vehicle, load_vehicle, sphere_vehicle, vehicle_path

_ATM_IDS = {"none": ATM_NONE, "us1962": ATM_US1962, "exponential": ATM_EXPONENTIAL}


@dataclass
class DigitalSetup:
    params: np.ndarray
    state: np.ndarray
    inputs: np.ndarray
    vehicle: Vehicle
    atm_h0_ft: float
    atm_dh_ft: float
    atm_columns: np.ndarray
    profile_v_fps: np.ndarray
    profile_rtg_ft: np.ndarray
    profile_crtg_ft: np.ndarray

    def flight_tables(self) -> tuple:
        """The table arguments of the digital kernels (fly_digital, report_frame), in their
        order: the atmosphere table, the vehicle's two-variable store, the guidance profiles."""
        v = self.vehicle
        return (self.atm_h0_ft, self.atm_dh_ft, self.atm_columns, v.fg2_x, v.fg2_p, v.fg2_y,
                self.profile_v_fps, self.profile_rtg_ft, self.profile_crtg_ft)


@functools.lru_cache(maxsize=32)
def _load_vehicle_cached(name: str, path: str, mtime_ns: int) -> Vehicle:
    """One parse per vehicle file and version: a sweep's thousands of runs must not re-read
    the TOML each time (it cost more than the 3dof flight). Safe to share: a Vehicle is frozen
    and its tables read-only. The path and mtime in the key make an edited file load again."""
    return load_vehicle(name)


@functools.lru_cache(maxsize=64)
def _vehicle_path(name: str, cwd: str) -> Path:
    # resolve() walks every folder of the path (realpath): once per name and working folder
    return vehicle_path(name).resolve()


def vehicle_for(scenario: Scenario) -> Vehicle:
    choice = scenario.vehicle
    if choice.kind == "file":
        path = _vehicle_path(choice.file, os.getcwd())
        try:
            mtime_ns = path.stat().st_mtime_ns
        except OSError:
            _vehicle_path.cache_clear()
            return load_vehicle(choice.file)  # let the loader report the missing file
        return _load_vehicle_cached(choice.file, str(path), mtime_ns)
    if choice.kind == "sphere":
        body = sphere_vehicle(choice.mass_slug, choice.area_ft2, choice.cd, choice.inertia_slug_ft2)
        inertias = {k: getattr(choice, k) for k in ("ixx_slug_ft2", "iyy_slug_ft2", "izz_slug_ft2")
                    if getattr(choice, k) is not None}
        return replace(body, **inertias) if inertias else body
    return sphere_vehicle(choice.mass_slug, 1.0, 0.0)


def load_profile(name):
    """Nominal-entry profile RTG_d(V), CRTG_d(V): CSV of v_fps, rtg_nm, crtg_nm, V increasing."""
    from sim_core.units import FT_PER_NM

    if name == "none":
        empty = np.zeros(0)
        return empty, empty.copy(), empty.copy()
    from sim_core.tables import read_csv

    columns = ("v_fps", "rtg_nm", "crtg_nm")
    try:
        table = read_csv(PROFILES_DIR / f"{name}.csv", comment="#", required=columns)
    except ValueError as exc:
        raise ValueError(f"guidance.profile: {exc}") from None
    if table.header[:3] != columns:
        raise ValueError(f"guidance.profile: {name}.csv must start with the header v_fps,rtg_nm,crtg_nm")
    data = np.column_stack([table.columns[c] for c in columns]) if len(table) else np.zeros((0, 3))
    order = np.argsort(data[:, 0])
    data = data[order]
    if np.any(np.diff(data[:, 0]) <= 0):
        raise ValueError(f"guidance.profile: {name}.csv velocities must be distinct")
    return (np.ascontiguousarray(data[:, 0]), np.ascontiguousarray(data[:, 1] * FT_PER_NM),
            np.ascontiguousarray(data[:, 2] * FT_PER_NM))


def initial_state(ic: InitialConditions, params: np.ndarray) -> np.ndarray:
    """State vector from Earth-relative initial conditions (ECI aligned with ECEF at t = 0)."""
    lat = math.radians(ic.latitude_deg)
    r = radius_from_seed_altitude_ft(ic.altitude_ft, lat, params[S.P_RE_FT], params[S.P_E2])
    g, s = math.radians(ic.flight_path_deg), math.radians(ic.heading_deg)
    v = ic.velocity_fps
    x = np.zeros(S.N_STATE)
    x[S.X_R_FT] = r
    x[S.X_RDOT_FPS] = v * math.sin(g)
    x[S.X_VN_FPS] = v * math.cos(g) * math.sin(s)
    x[S.X_VE_FPS] = v * math.cos(g) * math.cos(s) + r * params[S.P_OMEGA_RAD_S] * math.cos(lat)
    x[S.X_LAT_RAD] = lat
    x[S.X_XI_RAD] = math.radians(ic.longitude_deg)
    return x


def build_params(scenario: Scenario, vehicle: Vehicle) -> np.ndarray:
    p = np.zeros(S.N_PARAMS)
    e = scenario.earth
    p[S.P_GM_FT3_S2] = e.gm_ft3_s2
    p[S.P_J] = e.j
    p[S.P_RE_FT] = e.re_ft
    p[S.P_E2] = e.e2
    p[S.P_OMEGA_RAD_S] = e.omega_rad_s
    p[S.P_ATM_MODEL] = _ATM_IDS[scenario.atmosphere]
    p[S.P_RHO0_SLUG_FT3] = scenario.rho0_slug_ft3
    p[S.P_SCALE_HEIGHT_FT] = scenario.scale_height_ft
    p[S.P_DENSITY_SCALE] = scenario.density_scale
    p[S.P_MASS_SLUG] = vehicle.mass_slug
    p[S.P_S_FT2] = vehicle.s_ft2
    p[S.P_B_FT] = vehicle.b_ft
    p[S.P_C_FT] = vehicle.c_ft
    p[S.P_NOSE_RADIUS_FT] = vehicle.nose_radius_ft
    p[S.P_AERO_ON] = 0.0 if scenario.vehicle.kind == "vacuum" or scenario.atmosphere == "none" else 1.0
    p[S.P_EMISSIVITY] = DEFAULT_EMISSIVITY
    p[S.P_CONV_HEAT_K] = SUTTON_GRAVES_BTU
    p[S.P_RAD_HEAT_K] = SEED_RADIATIVE_K
    p[S.P_RAD_HEAT_EXP] = SEED_RADIATIVE_EXPONENT
    p[S.P_TGT_LAT_RAD] = math.radians(scenario.target_lat_deg)
    p[S.P_TGT_LON_RAD] = math.radians(scenario.target_lon_deg)
    p[S.P_CL_SCALE] = scenario.cl_scale
    p[S.P_CD_SCALE] = scenario.cd_scale
    return p


def digital_setup(scenario: Scenario) -> DigitalSetup:
    vehicle = vehicle_for(scenario)
    params = build_params(scenario, vehicle)
    table = load_us1962_table()
    prof_v, prof_rtg, prof_crtg = load_profile(scenario.profile)
    u = np.zeros(S.N_INPUTS)
    u[S.U_ALPHA_RAD] = math.radians(scenario.initial.alpha_deg)
    u[S.U_BETA_RAD] = math.radians(scenario.initial.beta_deg)
    u[S.U_MU_RAD] = math.radians(scenario.initial.bank_deg)
    return DigitalSetup(params, initial_state(scenario.initial, params), u, vehicle,
                        table.h0_ft, table.dh_ft, table.columns, prof_v, prof_rtg, prof_crtg)
