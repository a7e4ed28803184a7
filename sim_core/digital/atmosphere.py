"""Atmosphere models of the digital section: the U.S. Standard Atmosphere 1962 table lookup and
an exponential benchmark atmosphere.

The 1962 table (``assets/atmosphere/us1962.csv``, made by ``tools/make_us1962_table.py``) is on a
uniform geometric-altitude grid, so a lookup is one index computation and one linear
interpolation. Density is interpolated in sqrt(rho), as the 1965 study tabulated it "to compress
the range of variation"; beta_e = (1/rho) d rho/dh and the speed of sound are interpolated
linearly. Outside the grid the density is continued exponentially with the end row's beta_e.

The kernels take the table as plain arguments (h0_ft, dh_ft, columns) so they stay pure; load the
table once with ``load_us1962_table`` at set-up time.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from sim_core.jit import kernel
from sim_core.resources import ATMOSPHERE_TABLE_PATH  # noqa: F401  (re-exported)
from sim_core.units import FT_PER_M


# Model ids (the digital section's atmosphere switch).
ATM_NONE = 0  # vacuum: rho = 0, beta_e = 0
ATM_US1962 = 1  # U.S. Standard Atmosphere 1962 table
ATM_EXPONENTIAL = 2  # rho0 exp(-h / H) benchmark atmosphere (e.g. Betts' 0.002378, 23,800 ft)

# Column indices of AtmosphereTable.columns (the CSV's columns after h_ft).
COL_SQRT_RHO = 0  # sqrt(slug/ft^3)
COL_BETA_E = 1  # 1/ft
COL_A_FPS = 2  # ft/s
COL_T_R = 3  # deg R (molecular-scale temperature)
COL_P_PSF = 4  # lbf/ft^2

CSV_COLUMNS = ("h_ft", "sqrt_rho_sqrt_slug_ft3", "beta_e_per_ft", "a_fps", "t_r", "p_psf")

# 1962 sea-level speed of sound sqrt(1.4 * 287.053 J/(kg K) * 288.15 K) = 340.294 m/s. The
# exponential atmosphere defines no temperature; Mach there only indexes the aero tables, so
# the sea-level value is as good as any and keeps Mach = V / a finite.
A_SL_FPS = math.sqrt(1.4 * 287.053 * 288.15) * FT_PER_M  # 1116.450 ft/s

# Tolerance on each node's offset from h0 + i dh, relative to the table's span: the generator
# writes h_ft = i * dh exactly (repr), so only round-off (~1e-16) is legitimate.
_UNIFORM_RTOL = 1e-9


class AtmosphereTable(NamedTuple):
    h0_ft: float  # altitude of the first row, ft
    dh_ft: float  # uniform grid step, ft
    columns: np.ndarray  # (n, 5) float64 C-contiguous, indexed by the COL_* constants


class AtmosphereState(NamedTuple):
    rho_slug_ft3: float
    beta_e_per_ft: float
    a_fps: float
    t_r: float
    p_psf: float


def _read_table(path: Path) -> AtmosphereTable:
    from sim_core.tables import TableError, read_csv  # the project's one CSV reader

    path = Path(path)
    try:
        table = read_csv(path, comment="#")
    except TableError as exc:
        raise ValueError(f"atmosphere table {exc}") from None
    if table.header != CSV_COLUMNS:
        raise ValueError(f"atmosphere table {path}: header {','.join(table.header)!r}, "
                         f"expected {','.join(CSV_COLUMNS)!r}")
    data = np.column_stack([table.columns[name] for name in CSV_COLUMNS]).astype(np.float64)
    finite = np.isfinite(data).all(axis=1)
    if not finite.all():
        i = int(np.argmin(finite))
        raise ValueError(f"atmosphere table {path}: data row {i}: non-finite value in {data[i].tolist()!r}")
    if len(data) < 2:
        raise ValueError(f"atmosphere table {path}: {len(data)} data rows, need at least 2")
    h_ft = data[:, 0]
    dh_ft = (h_ft[-1] - h_ft[0]) / (len(h_ft) - 1)
    if not dh_ft > 0.0:
        raise ValueError(f"atmosphere table {path}: h_ft does not increase")
    # Each node must sit on h0 + i dh: checks the step and that no row is missing or repeated.
    expected_ft = h_ft[0] + dh_ft * np.arange(len(h_ft))
    off = np.abs(h_ft - expected_ft) > _UNIFORM_RTOL * max(abs(h_ft[0]), abs(h_ft[-1]), dh_ft)
    if off.any():
        i = int(np.argmax(off))
        raise ValueError(f"atmosphere table {path}: grid is not uniform: row {i} has "
                         f"h_ft = {h_ft[i]!r}, expected {expected_ft[i]!r} "
                         f"(step {dh_ft!r} ft from {h_ft[0]!r} ft)")
    if not (data[:, 1 + COL_SQRT_RHO] > 0.0).all():
        raise ValueError(f"atmosphere table {path}: sqrt_rho_sqrt_slug_ft3 must be positive")
    columns = np.ascontiguousarray(data[:, 1:])
    columns.setflags(write=False)  # shared by every caller through the cache: keep it intact
    return AtmosphereTable(float(h_ft[0]), float(dh_ft), columns)


@functools.lru_cache(maxsize=1)
def _default_table() -> AtmosphereTable:
    return _read_table(ATMOSPHERE_TABLE_PATH)


def load_us1962_table(path=ATMOSPHERE_TABLE_PATH) -> AtmosphereTable:
    """Read and check a 1962 table CSV; raises ValueError naming the problem.

    The default asset is read once and cached; other paths (tests, variants) are read each call.
    """
    # the default argument itself skips resolve(), whose realpath cost more than a 3dof run
    if path is ATMOSPHERE_TABLE_PATH or Path(path).resolve() == ATMOSPHERE_TABLE_PATH:
        return _default_table()
    return _read_table(Path(path))


@kernel
def us1962_lookup(h_ft, h0_ft, dh_ft, columns):
    """(rho_slug_ft3, beta_e_per_ft, a_fps) at geometric altitude h_ft from the 1962 table.

    Below the first row and above the last, rho continues exponentially with that row's beta_e
    (so a vehicle dipping below 0 ft at impact gets a finite, smooth value), beta_e and a held.
    NaN altitude gives NaN (int() of NaN is undefined, so it is caught first).
    """
    n = columns.shape[0]
    h_top_ft = h0_ft + (n - 1) * dh_ft
    if h_ft != h_ft:
        return np.nan, np.nan, np.nan
    if h_ft <= h0_ft:
        s = columns[0, COL_SQRT_RHO]
        beta = columns[0, COL_BETA_E]
        return s * s * math.exp(beta * (h_ft - h0_ft)), beta, columns[0, COL_A_FPS]
    if h_ft >= h_top_ft:
        s = columns[n - 1, COL_SQRT_RHO]
        beta = columns[n - 1, COL_BETA_E]
        return s * s * math.exp(beta * (h_ft - h_top_ft)), beta, columns[n - 1, COL_A_FPS]
    x = (h_ft - h0_ft) / dh_ft
    i = int(x)  # x > 0 here, so truncation is floor
    if i > n - 2:  # rounding at the very top
        i = n - 2
    f = x - i
    s = columns[i, COL_SQRT_RHO] + f * (columns[i + 1, COL_SQRT_RHO] - columns[i, COL_SQRT_RHO])
    beta = columns[i, COL_BETA_E] + f * (columns[i + 1, COL_BETA_E] - columns[i, COL_BETA_E])
    a = columns[i, COL_A_FPS] + f * (columns[i + 1, COL_A_FPS] - columns[i, COL_A_FPS])
    return s * s, beta, a


@kernel
def us1962_temperature_pressure(h_ft, h0_ft, dh_ft, columns):
    """(t_r, p_psf) at h_ft from the 1962 table, for telemetry.

    Pressure is interpolated geometrically (linear in ln p: pressure is near-exponential, so this
    is far closer than linear); temperature linearly. Outside the grid T is held and p follows
    the density extrapolation (p = rho R T with T held), consistent with us1962_lookup.
    """
    n = columns.shape[0]
    h_top_ft = h0_ft + (n - 1) * dh_ft
    if h_ft != h_ft:
        return np.nan, np.nan
    if h_ft <= h0_ft:
        return (columns[0, COL_T_R],
                columns[0, COL_P_PSF] * math.exp(columns[0, COL_BETA_E] * (h_ft - h0_ft)))
    if h_ft >= h_top_ft:
        return (columns[n - 1, COL_T_R],
                columns[n - 1, COL_P_PSF] * math.exp(columns[n - 1, COL_BETA_E] * (h_ft - h_top_ft)))
    x = (h_ft - h0_ft) / dh_ft
    i = int(x)
    if i > n - 2:
        i = n - 2
    f = x - i
    t = columns[i, COL_T_R] + f * (columns[i + 1, COL_T_R] - columns[i, COL_T_R])
    p = columns[i, COL_P_PSF] * math.exp(f * math.log(columns[i + 1, COL_P_PSF] / columns[i, COL_P_PSF]))
    return t, p


@kernel
def exponential_lookup(h_ft, rho0_slug_ft3, scale_height_ft):
    """(rho, beta_e, a_fps) of rho0 exp(-h / H): beta_e = -1/H exactly; a = 1962 sea level
    (the exponential model defines no temperature; Mach only indexes aero tables)."""
    return (rho0_slug_ft3 * math.exp(-h_ft / scale_height_ft), -1.0 / scale_height_ft, A_SL_FPS)


@kernel
def atmosphere_at(model, h_ft, h0_ft, dh_ft, columns, rho0_slug_ft3, scale_height_ft):
    """(rho_slug_ft3, beta_e_per_ft, a_fps) of the selected model id.

    ATM_NONE is vacuum (0, 0, sea-level a, so Mach stays finite). An unknown id gives NaN, so a
    wiring mistake shows up at once instead of flying a silent vacuum.
    """
    if model == ATM_US1962:
        return us1962_lookup(h_ft, h0_ft, dh_ft, columns)
    if model == ATM_EXPONENTIAL:
        return exponential_lookup(h_ft, rho0_slug_ft3, scale_height_ft)
    if model == ATM_NONE:
        return 0.0, 0.0, A_SL_FPS
    return np.nan, np.nan, np.nan


def us1962(h_ft: float) -> AtmosphereState:
    """The 1962 state at h_ft from the default table (plain Python; for tests and tools)."""
    table = load_us1962_table()
    rho, beta, a = us1962_lookup(float(h_ft), table.h0_ft, table.dh_ft, table.columns)
    t, p = us1962_temperature_pressure(float(h_ft), table.h0_ft, table.dh_ft, table.columns)
    return AtmosphereState(float(rho), float(beta), float(a), float(t), float(p))
