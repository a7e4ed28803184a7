"""The orbit studies of Howe's paper (seed 000) that the report plots: RK4's word length on an
Earth-Moon orbit against Kepler (Figure 1) and the energy-constraint term that holds an
integrator's decaying orbit (Figures 6-7). Numbers only; sim_core/studies/report.py draws them."""

from __future__ import annotations

import math

import numpy as np

# --- seed 000 Figure 1: RK4 word length on an Earth-Moon orbit ---------------------------------

FT_PER_M = 1.0 / 0.3048
GM_FT3_S2 = 3.986004418e14 * FT_PER_M**3
R_PERIGEE_FT = (6378.137e3 + 300e3) * FT_PER_M  # a 300-km perigee (the seed does not give one)
R_APOGEE_FT = 384400e3 * FT_PER_M  # the Earth-Moon distance


def two_body_rk4(dtype, dt_s, n_steps, every):
    """RK4 of the planar two-body problem with every operation in ``dtype`` (numpy scalars of
    one type stay in that type: float32 is the seed's 24-bit-mantissa single word)."""
    f = np.dtype(dtype).type
    mu, h, half, two, six = f(GM_FT3_S2), f(dt_s), f(0.5), f(2.0), f(6.0)
    a = 0.5 * (R_PERIGEE_FT + R_APOGEE_FT)
    vp = math.sqrt(GM_FT3_S2 * (2.0 / R_PERIGEE_FT - 1.0 / a))
    y = np.array([R_PERIGEE_FT, 0.0, 0.0, vp], dtype=dtype)

    def deriv(s):
        r2 = s[0] * s[0] + s[1] * s[1]
        r3 = r2 * np.sqrt(r2)
        k = -mu / r3
        return np.array([s[2], s[3], k * s[0], k * s[1]], dtype=dtype)

    out = [y.astype(np.float64)]
    for i in range(1, n_steps + 1):
        k1 = deriv(y)
        k2 = deriv(y + half * h * k1)
        k3 = deriv(y + half * h * k2)
        k4 = deriv(y + h * k3)
        y = y + (h / six) * (k1 + two * k2 + two * k3 + k4)
        if i % every == 0:
            out.append(y.astype(np.float64))
    return np.array(out)


def kepler_position(t_s):
    """Exact position (x, y) on the same orbit (start at perigee on +x), Newton on Kepler's eq."""
    a = 0.5 * (R_PERIGEE_FT + R_APOGEE_FT)
    e = (R_APOGEE_FT - R_PERIGEE_FT) / (R_APOGEE_FT + R_PERIGEE_FT)
    n = math.sqrt(GM_FT3_S2 / a**3)
    m = n * np.asarray(t_s, dtype=float)
    ea = m.copy()
    for _ in range(50):
        ea = ea - (ea - e * np.sin(ea) - m) / (1.0 - e * np.cos(ea))
    x = a * (np.cos(ea) - e)
    y = a * math.sqrt(1.0 - e * e) * np.sin(ea)
    return np.stack([x, y], axis=1)


def rk4_precision(dt_s=10.0):
    """Seed 000 Figure 1: RK4 in float32 and float64 from perigee to apogee of the Earth-Moon
    orbit against Kepler. Returns (t, exact positions, {dtype name: position error}, half
    period, steps)."""
    a = 0.5 * (R_PERIGEE_FT + R_APOGEE_FT)
    half_period = math.pi * math.sqrt(a**3 / GM_FT3_S2)
    n = int(half_period / dt_s)
    every = 100
    t = np.arange(0, n + 1, every) * dt_s
    exact = kepler_position(t)
    res = {}
    for dtype in (np.float32, np.float64):
        y = two_body_rk4(dtype, dt_s, n, every)
        res[np.dtype(dtype).name] = np.hypot(*(y[: len(t), :2] - exact).T)
    return t, exact, res, half_period, n


# --- seed 000 Figures 6-7: energy constraint -----------------------------------------------------

def energy_constraint(rho_p=0.121, rho_a=1.881, leak=2.0e-4, gain=2.0, orbits_off=75, orbits_on=10):
    """Dimensionless (mu = 1, r0 = 1) planar orbit; the horizontal velocity from the angular-
    momentum integral (Howe's Eq. 3.4), so the radial equation alone is integrated:
    rho'' = H^2/rho^3 - 1/rho^2 - leak rho' - k E rho', E = rho'^2/2 + H^2/(2 rho^2) - 1/rho - E0.
    ``leak`` is a small damping standing in for the analog integrators' error (which made
    Howe's Figure 7 decay); the constraint term -k E rho' drives E to 0 (dE/dt = -k E rho'^2)."""
    from scipy.integrate import solve_ivp

    a = 0.5 * (rho_p + rho_a)
    hmom = math.sqrt(2.0 * rho_a * rho_p / (rho_a + rho_p))  # H^2 = 2 r_a r_p / (r_a + r_p) with mu = 1
    e0 = -1.0 / (2.0 * a)
    period = 2.0 * math.pi * a**1.5
    t_on = orbits_off * period

    def rhs(t, y, k):
        rho, rdot = y
        en = 0.5 * rdot * rdot + hmom * hmom / (2 * rho * rho) - 1.0 / rho - e0
        return [rdot, hmom * hmom / rho**3 - 1.0 / rho**2 - leak * rdot - k * en * rdot]

    y0 = [rho_p, 0.0]
    s1 = solve_ivp(rhs, (0, t_on), y0, args=(0.0,), rtol=1e-10, atol=1e-12, max_step=period / 400)
    s2 = solve_ivp(rhs, (t_on, t_on + orbits_on * period), s1.y[:, -1], args=(gain,), rtol=1e-10, atol=1e-12,
                   max_step=period / 400)
    s6 = solve_ivp(rhs, (0, 3 * period), y0, args=(gain,), rtol=1e-10, atol=1e-12, max_step=period / 400)
    return s1, s2, s6, t_on, period


def apogees(sol):
    """(times, values) of the apogees (maxima of rho above 1) of a solution."""
    y = sol.y[0]
    idx = [i for i in range(1, len(y) - 1) if y[i] >= y[i - 1] and y[i] >= y[i + 1] and y[i] > 1.0]
    return sol.t[idx], y[idx]
