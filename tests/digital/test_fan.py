"""The fan (sim_core.digital.fan: many 3dof entries flown side by side, vectorized) against the
batch runner flying the same scenarios one by one through the executive (fly_digital).

The two integrate the same equations with the same RK4 and the same tables; they differ only in
rounding: the fan's sin/cos/exp/log are within 2 ulp of libm (tests/test_vecmath.py), and it
reads sin/cos of the flight-path angle and heading off the velocity instead of through atan2.
Such differences (1e-16 per evaluation) grow over an entry's ~2,000 frames to about 1e-12
relative (measured: end altitudes within 4e-9 ft, peaks within 2e-13). A wrong or missing term
moves an entry's end by feet and its peaks by 1e-6 or more. Hence the bounds: 1e-9 relative on
peaks and end quantities, the same end frame and the same end reason.
"""

import copy
import math
import random

import numpy as np
import pytest

from sim_core import variables as C
from sim_core.batch import run_batch
from sim_core.digital import state as S
from sim_core.digital.fan import ALPHA_HELD, PEAK_NAMES, fly_fan, stack_runs
from sim_core.geometry import great_circle_basis
from sim_core.studies.fan_runs import fan_key, fly_scenarios
from sim_core.digital.flight import alpha_program_arrays, fly_digital, report_frame
from sim_core.dos.modes import END_REASON_NAMES, MODE_OP, EndReason
from sim_core.prepare import digital_setup
from sim_core.scenario import ScenarioError, read_toml, resolve_scenario_path, scenario_from_dict

REL = 1e-9
END_CHANNELS = ("t_s", "h_ft", "lat_deg", "lon_deg", "v_fps", "gamma_deg", "sigma_deg", "qts_btu_ft2", "rtg_nm",
                "crtg_nm", "dr_err_nm", "cr_err_nm")


def load_scenario_doc(name):
    return read_toml(resolve_scenario_path(name), "scenario", ScenarioError)


def _doc(name, **changes):
    doc = load_scenario_doc(name)
    for dotted, value in changes.items():
        section, key = dotted.split(".")
        doc.setdefault(section, {})[key] = value
    return doc


def _close(a, b, scale):
    return abs(a - b) <= REL * max(abs(a), abs(b), scale)


def _assert_fan_matches_batch(docs):
    scenarios = [scenario_from_dict(copy.deepcopy(d), name=f"run{i}") for i, d in enumerate(docs)]
    assert len({fan_key(sc) for sc in scenarios}) == 1
    ends = fly_scenarios(scenarios)
    reasons = []
    for sc, end in zip(scenarios, ends):
        result = run_batch(sc)
        last = result.rows[-1]
        assert END_REASON_NAMES[end.end_reason] == result.summary["end_reason"], sc.name
        reasons.append(result.summary["end_reason"])
        for name in END_CHANNELS:
            if name == "sigma_deg" and abs(last[C.CH_GAMMA_DEG]) > 89.999:
                continue  # a vertical fall has no heading: atan2 of two signed zeros
            i = C.CHANNEL_NAMES.index(name)
            # angles and ranges on the scale of a degree / a nautical mile, the rest relative
            scale = 1.0 if name.endswith(("_deg", "_nm")) else 0.0
            assert _close(end.row[i], last[i], scale), (sc.name, name, end.row[i], last[i])
        for name in PEAK_NAMES:
            ref = result.summary["peaks"][name]
            assert _close(end.peaks[name]["value"], ref["value"], 0.0), (sc.name, name, end.peaks[name], ref)
            assert end.peaks[name]["t_s"] == ref["t_s"], (sc.name, name)
    return reasons


def test_a_fan_of_banks_entries_and_dispersions_matches_the_batch_runs():
    docs = [_doc("nominal_3dof", **{"initial.bank_deg": b}) for b in (-75.0, -30.0, 0.0, 20.0, 60.0)]
    docs += [
        _doc("nominal_3dof", **{"initial.flight_path_deg": -2.5, "initial.bank_deg": 40.0}),
        _doc("nominal_3dof", **{"initial.velocity_fps": 22000.0, "initial.heading_deg": 35.0}),
        _doc("nominal_3dof", **{"initial.latitude_deg": 28.5, "initial.longitude_deg": -80.6,
                                "initial.heading_deg": 120.0, "initial.alpha_deg": 20.0}),
        _doc("nominal_3dof", **{"dispersion.density_scale": 1.3, "dispersion.cl_scale": 0.9,
                                "dispersion.cd_scale": 1.1, "initial.bank_deg": -20.0}),
        _doc("nominal_3dof", **{"initial.beta_deg": 2.0, "initial.bank_deg": 10.0}),
        _doc("nominal_3dof", **{"initial.flight_path_deg": 1.0}),  # skips out: ends on tf
    ]
    reasons = _assert_fan_matches_batch(docs)
    assert {"end_of_entry_velocity", "tf"} <= set(reasons) or "end_of_entry_altitude" in reasons, reasons


def test_betts_shuttle_in_an_exponential_atmosphere_on_a_spherical_earth_matches():
    docs = [_doc("betts_shuttle_fixed", **{"initial.bank_deg": b, "initial.alpha_deg": a})
            for b, a in ((-45.0, 18.0), (-10.0, 18.0), (30.0, 30.0), (0.0, 40.0))]
    _assert_fan_matches_batch(docs)


@pytest.mark.parametrize("name", ["nesc_01_dropped_sphere_dragless", "nesc_04_sphere_drag_round_nonrotating",
                                  "nesc_05_sphere_drag_round_rotating", "nesc_06_sphere_drag_rotating",
                                  "nesc_09_cannonball_east", "nesc_10_cannonball_north"])
def test_the_nesc_spheres_fly_the_same_in_a_fan(name):
    doc = load_scenario_doc(name)
    if doc.get("run", {}).get("model", "3dof") != "3dof" or doc.get("events"):
        pytest.skip("not a 3dof check-case")
    # the case itself and one at a 30 % higher start
    higher = copy.deepcopy(doc)
    higher["initial"]["altitude_ft"] = 1.3 * doc["initial"]["altitude_ft"]
    _assert_fan_matches_batch([doc, higher])


def test_each_run_flies_the_same_whatever_runs_fly_beside_it():
    """The fan moves finished runs' columns around: any mixing would show here."""
    docs = [_doc("nominal_3dof", **{"initial.bank_deg": b, "initial.flight_path_deg": g})
            for b, g in ((-70.0, -1.2), (0.0, -3.0), (50.0, -1.2), (-20.0, 0.5), (80.0, -2.0), (10.0, -1.6))]
    scenarios = [scenario_from_dict(d, name=f"r{i}") for i, d in enumerate(docs)]
    together = fly_scenarios(scenarios)
    order = list(range(len(scenarios)))
    random.Random(7).shuffle(order)
    shuffled = fly_scenarios([scenarios[i] for i in order])
    for k, i in enumerate(order):
        alone = fly_scenarios([scenarios[i]])[0]
        for other in (shuffled[k], alone):
            np.testing.assert_allclose(other.row, together[i].row, rtol=1e-13, atol=1e-9)
            assert other.end_reason == together[i].end_reason
            assert other.peaks == together[i].peaks
    assert len({e.row[C.CH_T_S] for e in together}) > 3  # the runs did end at different frames


def _arrays(setups):
    """fly_fan's arguments for these setups: the runs, the great circles, the outputs."""
    n = len(setups)
    X, U, P = stack_runs(setups)
    p0, d0 = np.zeros((3, n)), np.zeros((3, n))
    for j in range(n):
        p0[:, j], d0[:, j] = great_circle_basis(0.0, 0.0, 0.0)
    outs = (np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros((4, n)), np.zeros((4, n), np.int64), np.zeros(n))
    return X, U, P, p0, d0, outs


def test_an_alpha_program_flies_as_in_fly_digital():
    v_fps, alpha_deg = alpha_program_arrays([3000.0, 12000.0, 20000.0, 26000.0], [15.0, 25.0, 35.0, 40.0])
    scenarios = [scenario_from_dict(_doc("nominal_3dof", **{"initial.bank_deg": b}), name=f"b{b}") for b in (-40.0, 0.0, 40.0)]
    setups = [digital_setup(sc) for sc in scenarios]
    sc0 = scenarios[0]
    X, U, P, p0, d0, (reason, ticks, peaks, peak_ticks, down) = _arrays(setups)
    tables = setups[0].flight_tables()
    fly_fan(X, U, P, p0, d0, sc0.frame_ticks, sc0.end_tick, sc0.stop_altitude_ft, sc0.stop_velocity_fps,
            *tables[:6], v_fps, alpha_deg, reason, ticks, peaks, peak_ticks, down, 0)
    for j, st in enumerate(setups):
        x, u = st.state.copy(), st.inputs.copy()
        rows = np.zeros((8192, C.N_CHANNELS))
        work, aux = np.zeros((6, S.N_STATE)), np.zeros(S.N_AUX)
        report_frame(rows[0], x, u, st.params, 0, float(MODE_OP), *tables, work[5], aux)
        nrows, why, tick = fly_digital(x, u, st.params, 0, sc0.frame_ticks, sc0.end_tick, sc0.stop_altitude_ft,
                                       sc0.stop_velocity_fps, *tables, rows, 1, work, aux, v_fps, alpha_deg)
        assert why == reason[j] and tick == ticks[j]
        np.testing.assert_allclose(X[:, j], x, rtol=REL)
        assert U[S.U_ALPHA_RAD, j] == pytest.approx(u[S.U_ALPHA_RAD], rel=REL)
        qbar = rows[:nrows, C.CH_QBAR_PSF]
        nz = rows[:nrows, C.CH_NZ_G]
        assert peaks[1, j] == pytest.approx(nz.max(), rel=REL)  # nz uses the frame's own alpha
        assert peaks[2, j] == pytest.approx(qbar.max(), rel=REL)
        assert peak_ticks[2, j] / 64000.0 == rows[int(np.argmax(qbar)), C.CH_T_S]
    # the program did fly: alpha at the end is the program's, not the initial 35 deg
    assert math.degrees(U[S.U_ALPHA_RAD, 0]) < 30.0


def test_runs_that_cannot_share_a_fan_are_refused():
    a = scenario_from_dict(_doc("nominal_3dof"), name="a")
    b = scenario_from_dict(_doc("nominal_3dof", **{"run.stop_altitude_ft": 60000.0}), name="b")
    hybrid = scenario_from_dict(_doc("nominal_fixed"), name="h")
    # a hybrid run flies in a hybrid fan (sim_core.hybrid_fan), never beside 3dof runs
    assert fan_key(hybrid) is not None and fan_key(hybrid) != fan_key(a)
    assert fan_key(a) != fan_key(b)
    with pytest.raises(ValueError, match="fan_key"):
        fly_scenarios([a, b])
    with pytest.raises(ValueError, match="fan_key"):
        fly_scenarios([a, hybrid])
    assert ALPHA_HELD.shape == (0,)


def test_a_run_that_goes_non_finite_ends_alone_and_the_others_fly_on():
    scenarios = [scenario_from_dict(_doc("nominal_3dof", **{"initial.bank_deg": b}), name=f"b{b}")
                 for b in (-30.0, 0.0, 30.0)]
    setups = [digital_setup(sc) for sc in scenarios]
    X, U, P, p0, d0, (reason, ticks, peaks, peak_ticks, down) = _arrays(setups)
    X[S.X_VN_FPS, 1] = np.nan  # a corrupted state in the middle column
    sc0 = scenarios[0]
    fly_fan(X, U, P, p0, d0, sc0.frame_ticks, sc0.end_tick, sc0.stop_altitude_ft, sc0.stop_velocity_fps,
            *setups[0].flight_tables()[:6], ALPHA_HELD, ALPHA_HELD, reason, ticks, peaks, peak_ticks, down, 0)
    assert END_REASON_NAMES[int(reason[1])] == END_REASON_NAMES[int(EndReason.NONFINITE)]
    assert ticks[1] == sc0.frame_ticks  # caught at the first frame it was checked
    healthy = fly_scenarios([scenarios[0], scenarios[2]])
    for j, end in ((0, healthy[0]), (2, healthy[1])):
        assert reason[j] == end.end_reason and ticks[j] / 64000.0 == end.row[C.CH_T_S]
        # flown beside the NaN run, each ends where it ends flown without it
        assert end.row[C.CH_R_FT] == pytest.approx(X[S.X_R_FT, j], rel=1e-13)
        assert end.row[C.CH_LAT_DEG] == pytest.approx(math.degrees(X[S.X_LAT_RAD, j]), abs=1e-9)


def test_downrange_past_half_way_round_the_earth_is_unwrapped_as_along_the_track():
    """alpha 18 deg (L/D 1.9) from the nominal entry flies ~11,600 nm: past the antipode of the
    entry point, where the end point's own great-circle angle wraps to the other side."""
    from sim_core.studies.sweep import fan_result_row, result_row

    sc = scenario_from_dict(_doc("nominal_3dof", **{"initial.alpha_deg": 18.0}), name="long")
    fan_row = fan_result_row(sc, fly_scenarios([sc])[0])
    batch_row = result_row(sc, run_batch(sc))
    half_way_nm = math.pi * sc.earth.re_ft / 6076.115486
    assert batch_row["downrange_nm"] > half_way_nm
    assert fan_row["downrange_nm"] == pytest.approx(batch_row["downrange_nm"], rel=REL)
    assert fan_row["crossrange_nm"] == pytest.approx(batch_row["crossrange_nm"], rel=REL, abs=REL)


@pytest.mark.parametrize("name", ["_kinematics", "_coefficients", "_forces"])
def test_the_vector_passes_compile_to_simd_code(name):
    """The fan is fast because these loops become SIMD code; a libm call or a table lookup
    slipped into one, or LLVM's run-time check limit (sim_core/jit.py) lost, makes them scalar
    again without changing a result. Compiled afresh (numba shows no assembly of cached code),
    they must hold packed double-precision instructions (SSE2's ...pd, or AVX's on ymm/zmm)."""
    import re

    import numba

    from sim_core.digital import fan
    from sim_core.jit import OPTIONS

    fresh = numba.njit(**{**OPTIONS, "cache": False})(getattr(fan, name).py_func)
    n = 64
    rng = np.random.default_rng(1)
    X, P, U = rng.random((S.N_STATE, n)) + 1.0, rng.random((S.N_PARAMS, n)) + 1.0, rng.random((S.N_INPUTS, n))
    W, D, R, T = rng.random((fan.N_WORK, n)) + 1.0, np.zeros((S.N_STATE, n)), np.zeros((fan.N_REPORT, n)), rng.random((4, n))
    curves, ps = rng.random((3, 7, n)), np.sort(rng.random((4, 7)), axis=1)
    args = {"_kinematics": (n, X, P, W), "_coefficients": (n, P, U, W, curves, ps), "_forces": (n, X, P, T, W, D, R)}
    fresh(*args[name])
    asm = "\n".join(fresh.inspect_asm().values())
    packed = re.findall(r"\bv?(?:mul|add|sub|div|sqrt|fmadd\d*)pd\b", asm)
    assert len(packed) >= 8, f"{name}: {len(packed)} packed double instructions: the loop is not vectorized"
