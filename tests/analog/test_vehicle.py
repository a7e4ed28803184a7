"""The TRFCS glider as data: trimmable, stable where claimed, Betts/Newtonian aero, Figure 17 jets,
a loader that rejects bad files, and the sphere used by the NESC check-cases."""

import math
import tomllib

import numpy as np
import pytest
from scipy.optimize import brentq

from sim_core.dos.function_generator import fg1, fg2
from tests.reference.toml_writer import to_toml as _to_toml
from sim_core.vehicle import (
    FG1_CL_BETA,
    FG1_CL_DA,
    FG1_CN_BETA,
    FG1_CN_DA,
    FG2_CD,
    FG2_CL,
    FG2_CM,
    FG2_CY_BETA,
    VEHICLE_DIR,
    Vehicle,
    aero_coefficients,
    load_vehicle,
    sphere_vehicle,
)

FLIGHT_ALPHAS_DEG = np.arange(15.0, 65.0 + 0.5, 1.0)  # the seed's 15-65 deg corridor, 1 deg steps
HYPERSONIC_MACH = 25.0
Q_PSF = 100.0


@pytest.fixture(scope="module")
def v() -> Vehicle:
    return load_vehicle("trfcs_glider")


def cm(v, alpha_deg, de_deg):
    return fg2(alpha_deg, de_deg, v.fg2_x[FG2_CM], v.fg2_p[FG2_CM], v.fg2_y[FG2_CM])


def coeff(v, i, alpha_deg, mach):
    return fg2(alpha_deg, mach, v.fg2_x[i], v.fg2_p[i], v.fg2_y[i])


def one(v, i, alpha_deg):
    return fg1(alpha_deg, v.fg1_x[i], v.fg1_y[i])


def trim_de_deg(v, alpha_deg):
    # brentq to 1e-10 deg: far below any tolerance used on the result.
    return brentq(lambda de: cm(v, alpha_deg, de), v.de_min_deg, v.de_max_deg, xtol=1e-10)


def dcm_dalpha_per_deg(v, alpha_deg, de_deg, h_deg=0.05):
    # One-sided slopes: Cm is piecewise linear in alpha, so at a breakpoint each side is a segment
    # slope and both must be negative; h is far shorter than any segment (>= 3 deg).
    right = (cm(v, alpha_deg + h_deg, de_deg) - cm(v, alpha_deg, de_deg)) / h_deg
    left = (cm(v, alpha_deg, de_deg) - cm(v, alpha_deg - h_deg, de_deg)) / h_deg
    return left, right


def short_period_rad_s(v, alpha_deg, q_psf):
    """omega = sqrt(-Cm_alpha q S c / Iyy): the seed's M = qSc Cm(a, dE) has no Cmq."""
    left, right = dcm_dalpha_per_deg(v, alpha_deg, trim_de_deg(v, alpha_deg))
    cm_alpha_per_rad = 0.5 * (left + right) * 180.0 / math.pi
    return math.sqrt(-cm_alpha_per_rad * q_psf * v.s_ft2 * v.c_ft / v.iyy_slug_ft2)


# ------------------------------------------------------------------------------------------------
# Layout
# ------------------------------------------------------------------------------------------------

def test_layout_for_the_kernels(v):
    # Exact shapes/dtypes: the kernels index these arrays directly.
    expected = {"fg1_x": (4, 16), "fg1_y": (4, 16), "fg2_x": (4, 16), "fg2_p": (4, 7),
                "fg2_y": (4, 7, 16), "jet_moment_ft_lbf": (6, 3), "jet_thrust_lbf": (6,)}
    for field, shape in expected.items():
        a = getattr(v, field)
        assert a.shape == shape and a.dtype == np.float64, field
        assert a.flags["C_CONTIGUOUS"] and not a.flags["WRITEABLE"], field
    assert v.name == "trfcs_glider" and v.source_path.endswith("trfcs_glider.toml")
    by_path = load_vehicle(VEHICLE_DIR / "trfcs_glider.toml")
    assert np.array_equal(by_path.fg2_y, v.fg2_y)
    # W = 203,000 lb to 0.01 %: the file rounds the slug mass to 0.01 slug.
    assert v.mass_slug * 32.174048556430446 == pytest.approx(203000.0, rel=1e-4)


# ------------------------------------------------------------------------------------------------
# Pitch: trim and static stability
# ------------------------------------------------------------------------------------------------

def test_trim_exists_within_elevator_range(v):
    # Exact sign test: Cm must change sign across [de_min, de_max] at every alpha in 15-65 deg,
    # and Cm must fall with dE (positive dE = TE down = nose down) so the trim is unique.
    de_grid = np.linspace(v.de_min_deg, v.de_max_deg, 261)
    for a in FLIGHT_ALPHAS_DEG:
        values = np.array([cm(v, a, de) for de in de_grid])
        assert np.all(np.diff(values) < 0.0), f"Cm not decreasing in dE at alpha {a}"
        assert values[0] > 0.0 > values[-1], f"no trim at alpha {a}"
        de = trim_de_deg(v, a)
        # >= 5 deg of elevator left beyond trim for control (design: >= 7 deg).
        assert v.de_min_deg + 5.0 <= de <= v.de_max_deg - 5.0, (a, de)


def test_trim_schedule_design_numbers(v):
    # The numbers quoted in the asset file, to 0.1 deg (its quoted precision).
    assert trim_de_deg(v, 15.0) == pytest.approx(17.4, abs=0.1)
    assert trim_de_deg(v, 35.0) == pytest.approx(0.0, abs=0.1)
    assert trim_de_deg(v, 65.0) == pytest.approx(-30.9, abs=0.1)


def test_statically_stable_at_trim(v):
    # dCm/dalpha < 0 on both sides of every trim point, with a modest margin: between -0.006 and
    # -0.003 per deg (the design's -0.0048..-0.0036 with slack).
    for a in FLIGHT_ALPHAS_DEG:
        left, right = dcm_dalpha_per_deg(v, a, trim_de_deg(v, a))
        for slope in (left, right):
            assert -0.006 < slope < -0.003, (a, slope)


def test_short_period_frequency(v):
    # Shuttle-like hypersonic short period at q = 100 psf: 0.3-1 rad/s over the corridor;
    # 0.59 rad/s at 35 deg as quoted in the file (to 0.01 rad/s, its quoted precision).
    omegas = [short_period_rad_s(v, a, Q_PSF) for a in FLIGHT_ALPHAS_DEG]
    assert 0.3 < min(omegas) and max(omegas) < 1.0
    assert short_period_rad_s(v, 35.0, Q_PSF) == pytest.approx(0.59, abs=0.01)


# ------------------------------------------------------------------------------------------------
# Lateral-directional
# ------------------------------------------------------------------------------------------------

def cn_beta_dyn(v, alpha_deg):
    a = math.radians(alpha_deg)
    return (one(v, FG1_CN_BETA, alpha_deg) * math.cos(a)
            - v.izz_slug_ft2 / v.ixx_slug_ft2 * one(v, FG1_CL_BETA, alpha_deg) * math.sin(a))


def test_cn_beta_dynamic_positive(v):
    # Claimed over the whole table, 0-80 deg (so over 15-65 with room); strict > 0, and >= 0.05/rad
    # inside the corridor so rounding of the table cannot flip it.
    for a in np.arange(0.0, 80.0 + 0.25, 0.5):
        assert cn_beta_dyn(v, a) > 0.0, a
    assert min(cn_beta_dyn(v, a) for a in FLIGHT_ALPHAS_DEG) > 0.05


def test_lateral_signs(v):
    # Sign claims of the file, checked at every table point and between (exact sign tests).
    alphas = np.arange(0.0, 80.0 + 0.25, 0.5)
    assert all(one(v, FG1_CL_BETA, a) < 0.0 for a in alphas)  # stable dihedral effect
    assert all(one(v, FG1_CL_DA, a) > 0.0 for a in alphas)  # +dA rolls right wing down
    assert one(v, FG1_CN_BETA, 15.0) > 0.0 > one(v, FG1_CN_BETA, 65.0)  # weathercock lost at high a
    assert one(v, FG1_CN_DA, 15.0) < 0.0 < one(v, FG1_CN_DA, 45.0)  # adverse low, proverse high
    assert v.cn_dr_per_rad < 0.0 < v.cl_dr_per_rad  # +dr = TE left: nose left, right wing down
    for mach in v.fg2_p[FG2_CY_BETA]:
        assert all(coeff(v, FG2_CY_BETA, a, mach) < 0.0 for a in alphas)


def test_lateral_control_departure_parameter(v):
    # LCDP = Cn_beta - Cl_beta Cn_da / Cl_da > 0 over 15-65 deg: aileron rolls the right way.
    for a in FLIGHT_ALPHAS_DEG:
        lcdp = (one(v, FG1_CN_BETA, a)
                - one(v, FG1_CL_BETA, a) * one(v, FG1_CN_DA, a) / one(v, FG1_CL_DA, a))
        assert lcdp > 0.0, (a, lcdp)


# ------------------------------------------------------------------------------------------------
# Lift and drag
# ------------------------------------------------------------------------------------------------

def betts_cl(a):
    return -0.20704 + 0.029244 * a


def betts_cd(a):
    return 0.07854 - 0.61592e-2 * a + 0.621408e-3 * a * a


NEWTONIAN_BODY_LIFT = 1.6  # the file's factor on the flat plate: the lifting body exceeds S


def newtonian(a_deg, cd0=0.04, k=NEWTONIAN_BODY_LIFT):
    a = math.radians(a_deg)
    return k * 2.0 * math.sin(a) ** 2 * math.cos(a), k * 2.0 * math.sin(a) ** 3 + cd0


def test_hypersonic_ld_max(v):
    # (L/D)max within 10 % of Betts' 1.9 and located in 15-22 deg, at every hypersonic Mach.
    alphas = np.arange(5.0, 80.0, 0.1)
    for mach in (8.0, 12.0, 25.0):
        ld = np.array([coeff(v, FG2_CL, a, mach) / coeff(v, FG2_CD, a, mach) for a in alphas])
        k = int(np.argmax(ld))
        assert ld[k] == pytest.approx(1.9, rel=0.10)
        assert 15.0 <= alphas[k] <= 22.0


def test_ld_falls_on_the_back_side(v):
    # Above (L/D)max (18 deg; 22 deg at M 1.2 where the drag rise moves it) L/D must fall
    # monotonically with alpha, so the pitch channel modulates range the same way everywhere.
    alphas = np.arange(5.0, 80.0, 0.25)
    for mach in v.fg2_p[FG2_CL]:
        ld = np.array([coeff(v, FG2_CL, a, mach) / coeff(v, FG2_CD, a, mach) for a in alphas])
        k = int(np.argmax(ld))
        assert alphas[k] <= 22.0, mach
        assert np.all(np.diff(ld[k:]) < 0.0), mach


def test_betts_at_35_deg(v):
    # 0.1 %: 35 deg is a breakpoint and the file rounds to 5 decimals (the brief allows a few %).
    assert coeff(v, FG2_CL, 35.0, HYPERSONIC_MACH) == pytest.approx(0.8165, rel=1e-3)
    assert coeff(v, FG2_CD, 35.0, HYPERSONIC_MACH) == pytest.approx(0.6242, rel=1e-3)


def test_betts_in_its_range(v):
    # At every breakpoint in 10-45 deg the hypersonic table is Betts' fit to 1e-5 (5-decimal
    # rounding); between breakpoints C_L is linear (exact), C_D's chord error is <= h^2 C_D''/8
    # = 5^2 * 0.00124 / 8 = 0.004.
    for a in v.fg2_x[FG2_CL]:
        if 10.0 <= a <= 45.0:
            assert coeff(v, FG2_CL, a, HYPERSONIC_MACH) == pytest.approx(betts_cl(a), abs=1e-5)
            assert coeff(v, FG2_CD, a, HYPERSONIC_MACH) == pytest.approx(betts_cd(a), abs=1e-5)
    for a in np.arange(10.0, 45.0, 0.5):
        assert coeff(v, FG2_CL, a, HYPERSONIC_MACH) == pytest.approx(betts_cl(a), abs=1e-5)
        assert coeff(v, FG2_CD, a, HYPERSONIC_MACH) == pytest.approx(betts_cd(a), abs=0.004)


def test_newtonian_at_high_alpha(v):
    # At 60 deg (a breakpoint, where the blend from Betts ends): 0.1 % of the scaled modified
    # Newtonian (rounding only). Between 60 and 65 deg the linear chords stay within 2 %.
    cl_n, cd_n = newtonian(60.0)
    assert coeff(v, FG2_CL, 60.0, HYPERSONIC_MACH) == pytest.approx(cl_n, rel=1e-3)
    assert coeff(v, FG2_CD, 60.0, HYPERSONIC_MACH) == pytest.approx(cd_n, rel=1e-3)
    for a in np.arange(60.0, 65.0, 0.5):
        cl_n, cd_n = newtonian(a)
        assert coeff(v, FG2_CL, a, HYPERSONIC_MACH) == pytest.approx(cl_n, rel=0.02)
        assert coeff(v, FG2_CD, a, HYPERSONIC_MACH) == pytest.approx(cd_n, rel=0.02)


def test_mach_dependence(v):
    # Hypersonic independence: M 8 and above identical (exact). Transonic drag rise: C_D at M 1.2
    # above both M 0.8 and M 2 in the corridor (sign test). Supersonic L/D a little higher than
    # hypersonic: (L/D)max at M 2 between 1.0x and 1.15x the hypersonic one.
    for i in (FG2_CL, FG2_CD, FG2_CY_BETA):
        for a in np.arange(0.0, 80.0, 0.5):
            assert coeff(v, i, a, 8.0) == coeff(v, i, a, 12.0) == coeff(v, i, a, 25.0)
    for a in (15.0, 20.0, 35.0, 50.0, 65.0):
        assert coeff(v, FG2_CD, a, 1.2) > max(coeff(v, FG2_CD, a, 0.8), coeff(v, FG2_CD, a, 2.0))
    alphas = np.arange(5.0, 80.0, 0.1)

    def ld_max(mach):
        return max(coeff(v, FG2_CL, a, mach) / coeff(v, FG2_CD, a, mach) for a in alphas)

    assert 1.0 < ld_max(2.0) / ld_max(25.0) < 1.15


# ------------------------------------------------------------------------------------------------
# Function generator against an independent interpolation
# ------------------------------------------------------------------------------------------------

def _table_point_errors(v):
    for i in range(4):
        for k, p in enumerate(v.fg2_p[i]):
            for j, a in enumerate(v.fg2_x[i]):
                yield fg2(a, p, v.fg2_x[i], v.fg2_p[i], v.fg2_y[i]) - v.fg2_y[i, k, j]
        for j, a in enumerate(v.fg1_x[i]):
            yield fg1(a, v.fg1_x[i], v.fg1_y[i]) - v.fg1_y[i, j]


def test_fg2_reproduces_table_points(v):
    # At a breakpoint the generator returns the stored number to 1e-15 absolute (a few ulp of
    # values <= 2): the seed kernel lands on a breakpoint with f = 1 and forms y0 + 1.0 (y1 - y0),
    # which may differ from y1 in the last bit. See the bit-exact test below.
    assert max(abs(e) for e in _table_point_errors(v)) <= 1e-15


def test_fg2_reproduces_table_points_bit_exactly(v):
    assert all(e == 0.0 for e in _table_point_errors(v))


def test_fg2_interpolates_linearly(v):
    # Against numpy: np.interp along alpha on every curve, then np.interp across the curves.
    # 1e-12 absolute: the two differ only in floating-point rounding of the same linear formula.
    rng = np.random.default_rng(1965)
    for i in range(4):
        xs, ps, ys = v.fg2_x[i], v.fg2_p[i], v.fg2_y[i]
        for a, p in zip(rng.uniform(xs[0] - 5, xs[-1] + 5, 300), rng.uniform(ps[0] - 1, ps[-1] + 1, 300)):
            along = np.array([np.interp(a, xs, ys[k]) for k in range(ys.shape[0])])
            expected = np.interp(p, ps, along)  # np.interp also holds the end values
            assert fg2(a, p, xs, ps, ys) == pytest.approx(expected, abs=1e-12)
        for a in rng.uniform(v.fg1_x[i, 0] - 5, v.fg1_x[i, -1] + 5, 100):
            assert fg1(a, v.fg1_x[i], v.fg1_y[i]) == pytest.approx(
                np.interp(a, v.fg1_x[i], v.fg1_y[i]), abs=1e-12)


def test_aero_coefficients_helper(v):
    # The helper is the kernels called from Python: identical numbers.
    c = aero_coefficients(v, 37.3, 6.1, -3.2)
    assert c["cl"] == coeff(v, FG2_CL, 37.3, 6.1)
    assert c["cd"] == coeff(v, FG2_CD, 37.3, 6.1)
    assert c["cm"] == cm(v, 37.3, -3.2)
    assert c["cy_beta_per_rad"] == coeff(v, FG2_CY_BETA, 37.3, 6.1)
    assert c["cn_beta_per_rad"] == one(v, FG1_CN_BETA, 37.3)
    assert c["cl_beta_per_rad"] == one(v, FG1_CL_BETA, 37.3)
    assert c["cn_da_per_rad"] == one(v, FG1_CN_DA, 37.3)
    assert c["cl_da_per_rad"] == one(v, FG1_CL_DA, 37.3)
    assert c["cn_dr_per_rad"] == v.cn_dr_per_rad and c["cl_dr_per_rad"] == v.cl_dr_per_rad


# ------------------------------------------------------------------------------------------------
# Reaction jets (seed 001 Figure 17)
# ------------------------------------------------------------------------------------------------

# command -> jets, and the sign each body axis (roll, pitch, yaw) must get (0: must cancel).
FIGURE_17 = [
    ("pitch up", (3,), (0, +1, 0)),
    ("pitch down", (4,), (0, -1, 0)),
    ("yaw right", (2, 6), (0, 0, +1)),
    ("yaw left", (1, 5), (0, 0, -1)),
    ("roll right", (2, 5), (+1, 0, 0)),
    ("roll left", (1, 6), (-1, 0, 0)),
    ("yaw right, roll left", (6,), (-1, 0, +1)),
    ("yaw right, roll right", (2,), (+1, 0, +1)),
    ("yaw left, roll left", (1,), (-1, 0, -1)),
    ("yaw left, roll right", (5,), (+1, 0, -1)),
]


@pytest.mark.parametrize("command, jets, signs", FIGURE_17, ids=[c[0] for c in FIGURE_17])
def test_jet_table_matches_figure_17(v, command, jets, signs):
    # Exact signs; "cancel" to 1e-9 ft lbf (the moments are exact products of the file's numbers).
    total = sum(v.jet_moment_ft_lbf[j - 1] for j in jets)
    for axis, sign in enumerate(signs):
        if sign == 0:
            assert abs(total[axis]) < 1e-9, (command, axis, total)
        else:
            assert np.sign(total[axis]) == sign, (command, axis, total)


def test_jet_authority(v):
    # Orbiter-class RCS: 0.5-3 deg/s^2 about each axis from one command (the file quotes
    # 0.93 pitch, 1.80 yaw, 2.09 roll).
    m = v.jet_moment_ft_lbf
    pitch = m[2, 1] / v.iyy_slug_ft2
    yaw = (m[1, 2] + m[5, 2]) / v.izz_slug_ft2
    roll = (m[1, 0] + m[4, 0]) / v.ixx_slug_ft2
    for accel in (pitch, yaw, roll):
        assert 0.5 < math.degrees(accel) < 3.0
    assert np.all(v.jet_thrust_lbf > 0.0) and v.jet_isp_s > 0.0 and v.jet_propellant_slug > 0.0
    assert np.allclose(v.jet_mass_flow_slug_s, v.jet_thrust_lbf / (v.jet_isp_s * 32.174048556430446))


# ------------------------------------------------------------------------------------------------
# Loader rejects bad files
# ------------------------------------------------------------------------------------------------

@pytest.fixture()
def good_doc():
    with (VEHICLE_DIR / "trfcs_glider.toml").open("rb") as f:
        return tomllib.load(f)


def test_round_trip_writer_is_faithful(tmp_path, good_doc, v):
    # Guards the bad-file tests below: an unmodified document must load to the same vehicle.
    path = tmp_path / "copy.toml"
    path.write_text(_to_toml(good_doc))
    w = load_vehicle(path)
    assert np.array_equal(w.fg2_y, v.fg2_y) and np.array_equal(w.jet_moment_ft_lbf, v.jet_moment_ft_lbf)


def _drop_point(doc):
    doc["fg2"]["cl"]["curves"][2].pop()


def _drop_curve(doc):
    doc["fg2"]["cd"]["curves"].pop()


def _swap_breakpoints(doc):
    xs = doc["fg1"]["cl_beta_per_rad"]["alpha_deg"]
    xs[3], xs[4] = xs[4], xs[3]


def _repeat_mach(doc):
    doc["fg2"]["cy_beta_per_rad"]["mach"][1] = doc["fg2"]["cy_beta_per_rad"]["mach"][0]


BAD_FILES = [
    ("missing key", lambda d: d["mass"].pop("ixx_slug_ft2"), "mass.ixx_slug_ft2", "missing"),
    ("missing table", lambda d: d.pop("jets"), "jets", "missing"),
    ("wrong type", lambda d: d["mass"].__setitem__("mass_slug", "heavy"), "mass.mass_slug", "number"),
    ("wrong type in a curve", lambda d: d["fg1"]["cn_da_per_rad"]["values"].__setitem__(4, "x"),
     "fg1.cn_da_per_rad.values[4]", "number"),
    ("short curve", _drop_point, "fg2.cl.curves[2]", "16"),
    ("missing curve", _drop_curve, "fg2.cd.curves", "7"),
    ("non-increasing alpha", _swap_breakpoints, "fg1.cl_beta_per_rad.alpha_deg", "increasing"),
    ("non-increasing Mach", _repeat_mach, "fg2.cy_beta_per_rad.mach", "increasing"),
    ("zero mass", lambda d: d["mass"].__setitem__("mass_slug", 0.0), "mass.mass_slug", "positive"),
    ("negative inertia", lambda d: d["mass"].__setitem__("iyy_slug_ft2", -1.0), "mass.iyy_slug_ft2", "positive"),
    ("zero area", lambda d: d["geometry"].__setitem__("s_ft2", 0.0), "geometry.s_ft2", "positive"),
    ("unknown key", lambda d: d["geometry"].__setitem__("span_ft", 78.0), "geometry.span_ft", "unknown"),
    ("elevator beyond Cm curves", lambda d: d["surfaces"].__setitem__("de_max_deg", 30.0),
     "surfaces.de_max_deg", "Cm curve"),
    ("non-unit jet direction", lambda d: d["jets"]["jet3"].__setitem__("direction", [0.0, 0.0, 2.0]),
     "jets.jet3.direction", "unit"),
]


@pytest.mark.parametrize("what, mutate, key, reason", BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_loader_rejects_bad_file(tmp_path, good_doc, what, mutate, key, reason):
    mutate(good_doc)
    path = tmp_path / "bad.toml"
    path.write_text(_to_toml(good_doc))
    with pytest.raises(ValueError) as info:
        load_vehicle(path)
    message = str(info.value)
    assert f": {key}: " in message and reason in message, message
    assert "\n" not in message  # one line


def test_loader_unknown_file(tmp_path):
    for name in ("no_such_vehicle", tmp_path / "missing.toml"):
        with pytest.raises(ValueError, match="unknown vehicle file") as info:
            load_vehicle(name)
        assert isinstance(info.value, FileNotFoundError)


def test_loader_invalid_toml(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("name = \n")
    with pytest.raises(ValueError, match="invalid TOML"):
        load_vehicle(path)


# ------------------------------------------------------------------------------------------------
# Sphere
# ------------------------------------------------------------------------------------------------

def test_sphere_vehicle():
    # NESC case 06 sphere: C_D exactly 0.1 at any alpha and Mach, everything else exactly zero.
    s = sphere_vehicle(1.0, 0.1963495, 0.1, inertia_slug_ft2=3.6)
    rng = np.random.default_rng(6)
    for a, m, de in zip(rng.uniform(-200, 200, 50), rng.uniform(0, 40, 50), rng.uniform(-50, 50, 50)):
        c = aero_coefficients(s, a, m, de)
        assert c["cd"] == 0.1
        assert all(value == 0.0 for key, value in c.items() if key != "cd")
    assert s.ixx_slug_ft2 == s.iyy_slug_ft2 == s.izz_slug_ft2 == 3.6
    assert s.s_ft2 == 0.1963495 and s.mass_slug == 1.0
    assert not np.any(s.jet_moment_ft_lbf) and not np.any(s.jet_thrust_lbf)
    assert s.fg2_y.shape == (4, 7, 16) and not s.fg2_y.flags["WRITEABLE"]
    with pytest.raises(ValueError, match="mass_slug"):
        sphere_vehicle(0.0, 1.0, 0.1)
