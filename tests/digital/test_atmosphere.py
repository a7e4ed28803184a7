"""U.S. Standard Atmosphere 1962: the generator's closed forms, the stored table and the lookup
kernels, against the 1962 report's values (docs/references.md) and independent re-computations."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from sim_core.digital import atmosphere as atm
from sim_core.units import FT_PER_M, SLUG_FT3_PER_KG_M3

REPO_ROOT = Path(__file__).resolve().parents[2]


def _load_generator():
    # tools/ is scripts, not a package: load the generator by path.
    spec = importlib.util.spec_from_file_location(
        "make_us1962_table", REPO_ROOT / "tools" / "make_us1962_table.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


gen = _load_generator()
TABLE = atm.load_us1962_table()
BOUNDARIES_FT = np.array(gen.LAYER_BOUNDARIES_M) * FT_PER_M
TOP_FT = TABLE.h0_ft + (TABLE.columns.shape[0] - 1) * TABLE.dh_ft

# 1962 report densities quoted in docs/references.md.
REPORT_KG_M3 = [(0.5, 1.1673), (10.0, 4.1351e-1), (77.0, 3.210e-5), (86.0, 6.617e-6),
                (97.0, 8.415e-7), (115.0, 4.623e-8), (132.0, 6.327e-9), (201.0, 3.231e-10)]
REPORT_SLUG_FT3 = [(0.0, 2.3769e-3), (100_000.0, 3.3182e-5), (200_000.0, 5.2704e-7),
                   (300_000.0, 4.6243e-9), (400_000.0, 3.6166e-11)]


def lookup(h_ft):
    return atm.us1962_lookup(h_ft, TABLE.h0_ft, TABLE.dh_ft, TABLE.columns)


# --- the 1962 report ----------------------------------------------------------------------------

# 0.1 %: the report prints 4-5 significant figures (up to 0.016 % rounding) and the table's
# interpolation adds < 0.01 % at these points; 0.1 % is the accuracy the project asks of the model.
@pytest.mark.parametrize("z_km, rho_kg_m3", REPORT_KG_M3)
def test_report_density_kg_m3(z_km, rho_kg_m3):
    h_ft = z_km * 1e3 * FT_PER_M
    expected = rho_kg_m3 * SLUG_FT3_PER_KG_M3
    assert lookup(h_ft)[0] == pytest.approx(expected, rel=1e-3)
    assert gen.us1962_us(h_ft)[0] == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize("h_ft, rho_slug_ft3", REPORT_SLUG_FT3)
def test_report_density_slug_ft3(h_ft, rho_slug_ft3):
    # 0.1 %: as above.
    assert lookup(h_ft)[0] == pytest.approx(rho_slug_ft3, rel=1e-3)
    assert atm.us1962(h_ft).rho_slug_ft3 == pytest.approx(rho_slug_ft3, rel=1e-3)


@pytest.mark.parametrize("z_km, rho_kg_m3", REPORT_KG_M3)
def test_table_interpolation_at_report_points(z_km, rho_kg_m3):
    # 0.01 %: the grid spacing was chosen so that linear interpolation of sqrt(rho) meets this
    # at the check points (measured worst 0.0055 %, at 97 km).
    h_ft = z_km * 1e3 * FT_PER_M
    assert lookup(h_ft)[0] == pytest.approx(gen.us1962_us(h_ft)[0], rel=1e-4)


def test_sea_level():
    s = atm.us1962(0.0)
    # T: 288.15 K = 518.67 deg R is a defining value; the CSV keeps 8 decimals.
    assert s.t_r == pytest.approx(518.67, abs=1e-6)
    # p: 101325 Pa = 2116.2166 psf; references quote 2116.22, so half a unit of the last digit.
    assert s.p_psf == pytest.approx(2116.22, abs=0.005)
    # a: sqrt(1.4 * 287.053 * 288.15) m/s = 1116.4503 ft/s; quoted as 1116.45, same reasoning.
    assert s.a_fps == pytest.approx(1116.45, abs=0.005)
    assert atm.A_SL_FPS == pytest.approx(s.a_fps, rel=1e-10)  # CSV rounding only
    # rho: 1.225 kg/m^3 (derived from p, R, T); 1e-4 covers the 1.225 rounding (4 figures).
    assert s.rho_slug_ft3 == pytest.approx(1.225 * SLUG_FT3_PER_KG_M3, rel=1e-4)


# --- the generator's closed forms, independently --------------------------------------------

def _independent_tm_k(z_m):
    """Tm(z) re-implemented from the references.md layer list, not from the generator."""
    r0, z90 = 6356.766e3, 90e3
    if z_m < z90:
        h_km = r0 * z_m / (r0 + z_m) / 1e3
        layers = [(0, 288.15, -6.5), (11, 216.65, 0.0), (20, 216.65, 1.0), (32, 228.65, 2.8),
                  (47, 270.65, 0.0), (52, 270.65, -2.0), (61, 252.65, -4.0), (79, 180.65, 0.0)]
        base, t, lapse = [lay for lay in layers if lay[0] <= h_km][-1]
        return t + lapse * (h_km - base)
    grads = [(90, 3), (100, 5), (110, 10), (120, 20), (150, 15), (160, 10), (170, 7), (190, 5),
             (230, 4), (300, 3.3), (400, 2.6), (500, 1.7), (600, 1.1), (700, None)]
    t, z_km = 180.65, z_m / 1e3
    for (zb, lapse), (zt, _) in zip(grads[:-1], grads[1:]):
        if z_km < zt or zt == 700:  # the top layer also serves z >= 700 km
            return t + lapse * (z_km - zb)
        t += lapse * (zt - zb)
    raise AssertionError("unreachable")


@pytest.mark.parametrize("z_km", [5.0, 15.0, 30.0, 50.0, 70.0, 85.0, 89.9, 95.0, 125.0, 155.0,
                                  200.0, 350.0, 550.0, 699.0])
def test_pressure_against_quadrature(z_km):
    # Integrate dp/p = -g(z) dz / (R Tm(z)) in geometric height from sea level with scipy quad,
    # breaking at the layer boundaries (kinks in Tm). 1e-9: quad's tolerance is set to 1e-13;
    # the residual is the closed forms' round-off. Checks the hydrostatics, not just Tm.
    z_m = z_km * 1e3
    def integrand(z):
        return 9.80665 * (6356.766e3 / (6356.766e3 + z)) ** 2 / (287.053 * _independent_tm_k(z))
    breaks = [0.0] + [b for b in gen.LAYER_BOUNDARIES_M if b < z_m] + [z_m]
    total = sum(quad(integrand, a, b, epsabs=0.0, epsrel=1e-13, limit=200)[0]
                for a, b in zip(breaks[:-1], breaks[1:]))
    tm, p_pa, rho, _, _ = gen.us1962_si(z_m)
    assert tm == pytest.approx(_independent_tm_k(z_m), rel=1e-12)
    assert p_pa == pytest.approx(101325.0 * math.exp(-total), rel=1e-9)
    assert rho == pytest.approx(p_pa / (287.053 * tm), rel=1e-14)


# --- beta_e --------------------------------------------------------------------------------

def test_beta_e_against_central_difference():
    # beta_e from the layer formula vs (ln rho(h+d) - ln rho(h-d)) / 2d of the generator's closed
    # form, d = 2 ft. Truncation ~ d^2/(6 L^2) with the temperature scale L >= 9 km gives < 1e-9;
    # round-off ~ 1e-15 / (2d) / |beta| < 1e-9. 1e-7 leaves a wide margin and still catches any
    # missing gravity or dTm/dh term (>= 1e-3). Points closer than 2d to a kink are skipped.
    d_ft = 2.0
    hs = np.concatenate([np.linspace(10.0, 300_000.0, 601), np.linspace(300_000.0, 2.29e6, 400)])
    checked = 0
    for h in hs:
        if np.min(np.abs(BOUNDARIES_FT - h)) < 2 * d_ft:
            continue
        diff = (math.log(gen.us1962_us(h + d_ft)[0]) - math.log(gen.us1962_us(h - d_ft)[0])) / (2 * d_ft)
        beta = gen.us1962_us(h)[1]
        assert beta < 0.0
        assert beta == pytest.approx(diff, rel=1e-7), h
        checked += 1
    assert checked > 990


def test_table_nodes_match_generator():
    # The asset is what the generator makes: at every node the lookup returns the closed form
    # to the CSV's 11 significant figures (1e-9 covers the squaring of sqrt(rho)).
    n = TABLE.columns.shape[0]
    assert TABLE.dh_ft == 500.0 and TABLE.h0_ft == 0.0 and TOP_FT >= 700e3 * FT_PER_M
    for i in range(0, n, 7):
        h = i * TABLE.dh_ft
        rho, beta, a = lookup(h)
        g_rho, g_beta, g_a, _, _ = gen.us1962_us(h)
        assert rho == pytest.approx(g_rho, rel=1e-9)
        assert beta == pytest.approx(g_beta, rel=1e-9)
        assert a == pytest.approx(g_a, rel=1e-9)


def test_interpolation_error_over_grid():
    # Between nodes: within 0.01 % wherever a cell holds no layer boundary (measured 0.0067 %);
    # in a cell with a kink in Tm the chord misses by up to dh |d beta| / 8 (measured 0.096 % at
    # 120 km), so 0.15 % there.
    rng = np.random.default_rng(1962)
    hs = rng.uniform(0.0, TOP_FT, 20_000)
    hs = np.concatenate([hs, BOUNDARIES_FT, BOUNDARIES_FT + 0.37 * TABLE.dh_ft])
    cell = np.floor(hs / TABLE.dh_ft)
    for h, c in zip(hs, cell):
        rel = lookup(h)[0] / gen.us1962_us(h)[0] - 1.0
        kink = np.any(np.floor(BOUNDARIES_FT / TABLE.dh_ft) == c)
        assert abs(rel) < (1.5e-3 if kink else 1e-4), h


def test_exponential_model():
    # Exact: the exponential model's beta_e is -1/H by definition, no interpolation involved.
    rho0, scale_ft = 0.002378, 23_800.0  # Betts' benchmark atmosphere
    for h in (-500.0, 0.0, 100_000.0, 260_000.0):
        rho, beta, a = atm.exponential_lookup(h, rho0, scale_ft)
        assert beta == -1.0 / scale_ft
        assert rho == pytest.approx(rho0 * math.exp(-h / scale_ft), rel=1e-15)
        assert a == atm.A_SL_FPS
        assert atm.atmosphere_at(atm.ATM_EXPONENTIAL, h, TABLE.h0_ft, TABLE.dh_ft, TABLE.columns,
                                 rho0, scale_ft) == (rho, beta, a)


def test_model_dispatch():
    # Exact: atmosphere_at only selects a model.
    args = (TABLE.h0_ft, TABLE.dh_ft, TABLE.columns, 0.002378, 23_800.0)
    h = 123_456.0
    assert atm.atmosphere_at(atm.ATM_US1962, h, *args) == lookup(h)
    assert atm.atmosphere_at(atm.ATM_NONE, h, *args) == (0.0, 0.0, atm.A_SL_FPS)
    assert all(math.isnan(v) for v in atm.atmosphere_at(99, h, *args))


# --- continuity and the ends ---------------------------------------------------------------

def test_density_monotone_and_finite_everywhere():
    # Strictly decreasing and finite from 20,000 ft below sea level to 100 km above the top.
    # Steps of 61.7 ft are off the 500 ft grid, so every cell is entered at several phases.
    hs = np.arange(-20_000.0, TOP_FT + 328_000.0, 61.7)
    out = np.array([lookup(h) for h in hs])
    assert np.all(np.isfinite(out))
    assert np.all(np.diff(out[:, 0]) < 0.0)
    assert np.all(out[:, 0] > 0.0) and np.all(out[:, 1] < 0.0) and np.all(out[:, 2] > 0.0)
    tp = np.array([atm.us1962_temperature_pressure(h, TABLE.h0_ft, TABLE.dh_ft, TABLE.columns)
                   for h in hs])
    assert np.all(np.isfinite(tp)) and np.all(np.diff(tp[:, 1]) < 0.0)


def test_extrapolation_joins_the_table():
    # Continuous at both ends (1e-12: round-off of exp at ~0), and exponential with the end row's
    # beta_e outside (1e-12: the same formula, written out here).
    cols = TABLE.columns
    rho0, beta0, a0 = lookup(0.0)
    assert lookup(-1e-6)[0] == pytest.approx(rho0, rel=1e-12)
    rho_m, beta_m, a_m = lookup(-3000.0)
    assert rho_m == pytest.approx(cols[0, 0] ** 2 * math.exp(-3000.0 * cols[0, 1]), rel=1e-12)
    assert (beta_m, a_m) == (cols[0, 1], cols[0, 2])
    top = lookup(TOP_FT)
    assert lookup(TOP_FT - 1e-6)[0] == pytest.approx(top[0], rel=1e-9)
    rho_hi, beta_hi, a_hi = lookup(TOP_FT + 50_000.0)
    assert rho_hi == pytest.approx(cols[-1, 0] ** 2 * math.exp(50_000.0 * cols[-1, 1]), rel=1e-12)
    assert (beta_hi, a_hi) == (cols[-1, 1], cols[-1, 2])
    assert all(math.isnan(v) for v in lookup(float("nan")))


def test_temperature_pressure_lookup():
    # T within 1 deg R (linear chord across a Tm kink misses by up to dh |dL| / 4: measured
    # 0.65 deg R at 120 km); p within 1e-4 (geometric interpolation, measured 1.5e-5).
    rng = np.random.default_rng(7)
    for h in np.concatenate([rng.uniform(0.0, TOP_FT, 3000), BOUNDARIES_FT]):
        t_r, p_psf = atm.us1962_temperature_pressure(h, TABLE.h0_ft, TABLE.dh_ft, TABLE.columns)
        _, _, _, g_t, g_p = gen.us1962_us(h)
        assert t_r == pytest.approx(g_t, abs=1.0)
        assert p_psf == pytest.approx(g_p, rel=1e-4)


# --- the loader ---------------------------------------------------------------------------------

def test_default_table_cached_and_well_formed():
    assert atm.load_us1962_table() is atm.load_us1962_table()
    cols = TABLE.columns
    assert cols.dtype == np.float64 and cols.flags.c_contiguous and cols.shape[1] == 5
    assert not cols.flags.writeable  # shared through the cache


def _write(tmp_path, lines):
    path = tmp_path / "bad.csv"
    path.write_text("# a comment\n" + "\n".join(lines) + "\n")
    return path


HEADER = ",".join(atm.CSV_COLUMNS)
GOOD_ROWS = [f"{h},0.04,-3e-5,1100,500,2000" for h in (0.0, 500.0, 1000.0, 1500.0)]


def test_loader_accepts_a_small_good_table(tmp_path):
    t = atm.load_us1962_table(_write(tmp_path, [HEADER] + GOOD_ROWS))
    assert (t.h0_ft, t.dh_ft, t.columns.shape) == (0.0, 500.0, (4, 5))


@pytest.mark.parametrize("lines, message", [
    ([HEADER] + GOOD_ROWS[:2] + ["1100.0,0.04,-3e-5,1100,500,2000"] + GOOD_ROWS[3:],
     "not uniform"),
    ([HEADER] + GOOD_ROWS[:2] + GOOD_ROWS[3:], "not uniform"),  # a missing row
    (["h_ft,rho,beta_e_per_ft,a_fps,t_r,p_psf"] + GOOD_ROWS, "header"),
    # read by sim_core.tables: the line named (the file's line 1 is a comment, 2 the header)
    ([HEADER] + GOOD_ROWS[:2] + ["1000.0,0.04,-3e-5,1100,500"], "line 5: 5 cells, expected 6"),
    ([HEADER] + GOOD_ROWS[:2] + ["1000.0,0.04,abc,1100,500,2000"], "line 5: beta_e_per_ft = 'abc' is not a number"),
    ([HEADER] + GOOD_ROWS[:2] + ["1000.0,0.04,nan,1100,500,2000"], "non-finite"),
    ([HEADER] + GOOD_ROWS[:1], "at least 2"),
    ([HEADER] + GOOD_ROWS[::-1], "does not increase"),
    ([], "no header"),
])
def test_loader_rejects_bad_tables(tmp_path, lines, message):
    with pytest.raises(ValueError, match=message):
        atm.load_us1962_table(_write(tmp_path, lines))
