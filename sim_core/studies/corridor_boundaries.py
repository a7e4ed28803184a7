"""The entry corridor's boundaries in altitude against speed (equilibrium glide, constant dynamic
pressure, the stagnation-temperature limit), for the report's corridor plot."""

from __future__ import annotations

import numpy as np

from sim_core.variables import BY_NAME as _VARIABLES

TS_LIMIT_R = _VARIABLES["Ts_R"].limit_max  # the dictionary's stagnation-temperature limit


def _density_inverse(rho_target, h_grid, rho_grid):
    """Altitude where the (monotone) density equals rho_target, by log-linear interpolation."""
    lr = np.log(rho_grid[::-1])
    return np.interp(np.log(rho_target), lr, h_grid[::-1], left=np.nan, right=np.nan)


def corridor_lines(v_fps, mass_slug, s_ft2, nose_radius_ft=1.0, cls=(0.4, 0.8), qbar_psf=400.0, ts_limit_r=TS_LIMIT_R,
                   atmosphere="us1962", re_ft=20925646.33, gm=1.4076443e16):
    """Altitude vs speed of: equilibrium glide for each C_L (lift = weight - centrifugal,
    rho = 2 m (g - V^2/r) / (S C_L V^2)), constant dynamic pressure, and the stagnation-
    temperature limit (Sutton-Graves q = K sqrt(rho/R_n) (V/1e4)^3 = eps sigma T^4)."""
    from sim_core.digital.heating import DEFAULT_EMISSIVITY, SUTTON_GRAVES_BTU

    sigma_b = 4.7564e-13
    h_grid = np.linspace(0.0, 500000.0, 2001)
    if atmosphere == "exponential":
        rho_grid = 0.002378 * np.exp(-h_grid / 23800.0)
    else:
        from sim_core.digital.atmosphere import us1962

        rho_grid = np.array([us1962(h).rho_slug_ft3 for h in h_grid])
    v = np.asarray(v_fps, dtype=float)
    r = re_ft + 250000.0
    g = gm / r**2
    out = {}
    for cl in cls:
        need = 2.0 * mass_slug * np.maximum(g - v * v / r, 1e-9) / (s_ft2 * cl * v * v)
        out[f"equilibrium glide C_L = {cl:g}"] = _density_inverse(need, h_grid, rho_grid)
    out[f"qbar = {qbar_psf:g} psf"] = _density_inverse(2.0 * qbar_psf / (v * v), h_grid, rho_grid)
    qdot = DEFAULT_EMISSIVITY * sigma_b * ts_limit_r**4
    rho_t = nose_radius_ft * (qdot / (SUTTON_GRAVES_BTU * (v / 1e4) ** 3)) ** 2
    out[f"Ts = {ts_limit_r:g} R"] = _density_inverse(rho_t, h_grid, rho_grid)
    return out
