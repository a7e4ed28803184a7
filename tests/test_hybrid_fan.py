"""The hybrid fan (sim_core.hybrid_fan: many full hybrid runs in lockstep) against run_batch
flying each run alone through the executive.

The fan calls the machine's own per-run functions (sim_core.machine_kernel), so on one build it
does the same arithmetic in the same order and must agree to the bit. The bound asked of it is
1e-9 relative (the same end frame, end reason and peak times); the tests check the bit, which
implies it: in the 1965 fidelity any rounding difference would soon flip a converter's code (one
LSB of alpha is 1e-4 rad) and grow far past 1e-9, so a bound looser than the bit would hide a
divergence only until it grows. Runs are shortened (tf_s) where the case is about the
arithmetic, not the whole entry, to keep the suite's time.
"""

import copy
import math

import numpy as np
import pytest

from sim_core import variables as C
from sim_core.analog import state as Y
from sim_core.batch import run_batch
from sim_core.dos.modes import END_REASON_NAMES, EndReason
from sim_core.hybrid_fan import PEAK_NAMES, fly_hybrid_fan, hybrid_fan_key, prepare_run
from sim_core.scenario import ScenarioError, read_toml, resolve_scenario_path, scenario_from_dict
from tests.analog.test_hybrid_entry import rise_after_first_pullout_ft


def _doc(name="nominal", **changes):
    doc = copy.deepcopy(read_toml(resolve_scenario_path(name), "scenario", ScenarioError))
    for dotted, value in changes.items():
        section, key = dotted.split(".")
        doc.setdefault(section, {})[key] = value
    return doc


def _scenario(i, doc):
    return scenario_from_dict(copy.deepcopy(doc), name=f"run{i}")


def _assert_same_as_batch(scenario, end):
    result = run_batch(scenario)
    rows = result.rows
    assert END_REASON_NAMES[end.end_reason] == result.summary["end_reason"], scenario.name
    assert np.array_equal(end.row, rows[-1], equal_nan=True), (
        scenario.name, [C.CHANNEL_NAMES[i] for i in np.flatnonzero(end.row != rows[-1])])
    for name in PEAK_NAMES:
        assert end.peaks[name] == result.summary["peaks"][name], (scenario.name, name)
    assert end.propellant_used_slug == rows[0, C.CH_PROPELLANT_SLUG] - rows[-1, C.CH_PROPELLANT_SLUG]
    return rows


# TRFCS entries, each a different path through the laws, flown as one fan
CASES = {
    "nominal": _doc(**{"run.tf_s": 420.0}),
    "dispersed": _doc(**{"run.tf_s": 420.0, "initial.flight_path_deg": -1.31, "initial.velocity_fps": 24040.0,
                         "initial.heading_deg": 0.12, "dispersion.density_scale": 1.06, "dispersion.cl_scale": 0.97,
                         "dispersion.cd_scale": 1.035, "dispersion.tdot_sensor_bias_R_s": 0.12}),
    "fixed_alpha_35": _doc("nominal_fixed", **{"run.tf_s": 420.0}),
    "manual": _doc(**{"run.tf_s": 420.0, "control.mode": "manual", "control.tdot_cmd_R_s": 0.6,
                      "control.bank_trim_deg": 4.0}),
    "steep_howe": _doc(**{"run.tf_s": 420.0, "initial.flight_path_deg": -2.0, "run.howe_compensation": True}),
}


# the skip bank's keys, all 0 in the shipped law: the candidate file's skip bank (its deficit bank,
# climb term and side) on a fast, steep entry. The shipped law's range bank (its load-factor limit
# included) flies in every other case, to the end of the entry in the whole-entry test
CASES["skip_bank"] = _doc(**{"run.tf_s": 420.0, "initial.flight_path_deg": -1.8, "initial.velocity_fps": 24500.0,
                             "control.trfcs": "trfcs_skip_bank"})


@pytest.fixture(scope="module")
def fan_ends():
    scenarios = [_scenario(i, d) for i, d in enumerate(CASES.values())]
    return scenarios, fly_hybrid_fan(scenarios)


def test_the_cases_fly_the_laws_keys_the_shipped_law_leaves_at_0_and_its_range_bank(fan_ends):
    """The cases are not one law again: the skip-bank case's machine has the skip bank's keys set,
    the nominal's the range bank's (the bit agreement of their flights is
    test_each_fan_run_equals_the_run_flown_alone's)."""
    from sim_core.analog import params as A

    scenarios, ends = fan_ends
    skip = prepare_run(scenarios[list(CASES).index("skip_bank")]).machine
    for index in (A.AP_K_MU_SKIP, A.AP_K_MU_SKIP_HDOT, A.AP_SKIP_SINK_FPS, A.AP_SKIP_SIDE_FT, A.AP_K_ALPHA_HDOT):
        assert skip.ap[index] != 0.0, index
    nominal = prepare_run(scenarios[list(CASES).index("nominal")]).machine
    for index in (A.AP_K_MU_RANGE, A.AP_K_MU_RANGE_I, A.AP_RANGE_BANK_MAX, A.AP_RANGE_BANK_NZ_G):
        assert nominal.ap[index] != 0.0, index


@pytest.mark.parametrize("index", range(len(CASES)), ids=list(CASES))
def test_each_fan_run_equals_the_run_flown_alone(fan_ends, index):
    scenarios, ends = fan_ends
    _assert_same_as_batch(scenarios[index], ends[index])


def test_a_whole_dispersed_entry_to_its_end_with_the_rise_after_the_pull_out():
    """Two whole entries (to the end-of-entry speed) at a 1 ms analog step, as the benchmark and
    the Monte Carlo fly them; the rise after the first pull-out as the entry tests measure it."""
    docs = [_doc(**{"run.analog_step_s": 0.001}),
            _doc(**{"run.analog_step_s": 0.001, "dispersion.cd_scale": 1.05, "dispersion.density_scale": 0.95})]
    scenarios = [_scenario(i, d) for i, d in enumerate(docs)]
    for sc, end in zip(scenarios, fly_hybrid_fan(scenarios)):
        rows = _assert_same_as_batch(sc, end)
        assert end.end_reason == EndReason.VELOCITY
        assert end.rise_after_first_pullout_ft == rise_after_first_pullout_ft(rows)
        for name in ("rtg_nm", "crtg_nm", "dr_err_nm", "cr_err_nm"):
            assert end.final_range_errors_nm[name] == rows[-1, C.CHANNEL_NAMES.index(name)]


def test_failures_set_at_the_start_and_the_ideal_fidelity():
    """Failures at t = 0 (jet stuck on, nose sensor, guidance frozen), and the ideal fidelity
    (a different machine schedule: the fan splits it into a fan of its own)."""
    events = ([{"t_s": 0.0, "failure": "jet_stuck_on", "jet": 3}], [{"t_s": 0.0, "failure": "nose_sensor"}],
              [{"t_s": 0.0, "failure": "guidance_frozen"}, {"t_s": 0.0, "input": "tdot_cmd_R_s", "value": 1.0}])
    docs = [dict(_doc(**{"run.tf_s": 200.0}), events=ev) for ev in events]
    docs.append(_doc(**{"run.tf_s": 40.0, "run.fidelity": "ideal"}))
    scenarios = [_scenario(i, d) for i, d in enumerate(docs)]
    assert all(hybrid_fan_key(sc) is None for sc in scenarios[:3])  # the sweeps fly these one by one
    ends = fly_hybrid_fan(scenarios)
    for sc, end in zip(scenarios, ends):
        _assert_same_as_batch(sc, end)
    # the start events did reach the machine the fan flew
    inp = [prepare_run(sc).machine.inp for sc in scenarios[:3]]
    assert inp[0][Y.I_JET_STUCK_ON] == 3 and inp[1][Y.I_SENSOR_FAIL] == 1
    assert inp[2][Y.I_GUIDANCE_FAIL] == Y.GUIDANCE_FROZEN and inp[2][Y.I_TDOT_CMD_R_S] == 1.0


def test_a_run_gives_the_same_row_whatever_flies_beside_it_and_a_non_finite_run_ends_alone():
    docs = [_doc(**{"run.tf_s": 60.0, "dispersion.density_scale": 1.0 + 0.02 * k}) for k in range(5)]
    scenarios = [_scenario(i, d) for i, d in enumerate(docs)]
    alone = [fly_hybrid_fan([sc])[0] for sc in scenarios[:2]]
    runs = [prepare_run(sc) for sc in scenarios]
    runs[2].machine.y[Y.Y_Q] = math.nan  # a fault: the pitch rate leaves the real numbers
    order = [4, 2, 1, 3, 0]
    mixed = fly_hybrid_fan([runs[j] for j in order])
    by_run = dict(zip(order, mixed))
    for j in (0, 1):
        assert np.array_equal(by_run[j].row, alone[j].row)
        assert by_run[j].peaks == alone[j].peaks and by_run[j].end_reason == alone[j].end_reason
    bad = by_run[2]
    assert bad.end_reason == EndReason.NONFINITE
    assert bad.end_time_s < 2.0  # on its first check after the fault
    assert all(by_run[j].end_reason == EndReason.TF and by_run[j].end_time_s == 60.0 for j in (0, 1, 3, 4))


def test_telemetry_every_k_rows_for_chosen_runs():
    scenarios = [_scenario(i, _doc(**{"run.tf_s": 30.0, "dispersion.cl_scale": 1.0 + 0.01 * i})) for i in range(3)]
    ends = fly_hybrid_fan(scenarios, telemetry_every=4, telemetry_runs=[1])
    assert ends[0].telemetry is None and ends[2].telemetry is None
    rows = run_batch(scenarios[1]).rows
    tel = ends[1].telemetry
    assert np.array_equal(tel, rows[::4])


def _fresh_asm(kernel, *args):
    """The assembly of a pass compiled afresh (numba shows no assembly of cached code)."""
    import numba

    options = {k: v for k, v in kernel.targetoptions.items() if k != "nopython"}
    fresh = numba.njit(**{**options, "cache": False})(kernel.py_func)
    fresh(*args)
    return "\n".join(fresh.inspect_asm().values())


def _packed(asm):
    import re

    return len(re.findall(r"\bv?(?:mul|add|sub|div|sqrt|fmadd\d*)pd\b", asm))


def _pass_args(name):
    from sim_core import hybrid_fan as H

    rng = np.random.default_rng(1)
    A = rng.random(H.N_FLAT)
    trim_alpha, trim_de = np.sort(rng.random(16)), rng.random(16)
    xs, ps = np.sort(rng.random(16)), np.sort(rng.random(7))
    return {"_attitude_pass": (64, A), "_laws_pass": (64, A),
            "_fg_segments_pass": (64, A, True, True, 2.0**-13, 8192.0, 0.004, tuple(xs), tuple(ps), tuple(ps)),
            "_fg_out_pass": (64, A, True, True, 2.0**-10, 8192.0),
            "_trim_pass": (64, A, trim_alpha, trim_de), "_controls_pass": (64, A),
            "_update_pass": (64, A, False, 0.001)}[name]


def _host_cpu():
    import llvmlite.binding as llvm

    return llvm.get_host_cpu_name()


# On AMD Zen 3 (znver3) LLVM's cost model keeps the trim pass scalar: its table lookup is 56
# selects (blends), which that target prices above the scalar loop. Measured there: none of four
# forms vectorised (the table hoisted into scalars and the selects fully unrolled included), while
# a plain loop over the same rows does. The pass is then correct but scalar; the other passes are
# SIMD on every CPU seen here.
_SCALAR_ON = {"_trim_pass": ("znver3",)}


@pytest.mark.parametrize("name", ["_attitude_pass", "_fg_segments_pass", "_fg_out_pass", "_laws_pass", "_trim_pass",
                                  "_controls_pass", "_update_pass"])
def test_the_step_passes_compile_to_simd_code(name, request):
    """The analog step over the runs is SIMD loops, as the 3-DOF fan's passes are
    (tests/digital/test_fan.py): each pass but the scalar one (the function generator's table
    searches, the jets' duty cycles, bit logic and torque table), compiled afresh, holds packed double
    instructions. (A libm call, a load at a computed index or a view whose strides LLVM cannot
    see in a pass would leave it a scalar loop, with no error: this is what catches it.)"""
    from sim_core import hybrid_fan as H

    if _host_cpu() in _SCALAR_ON.get(name, ()):
        request.applymarker(pytest.mark.xfail(reason=f"LLVM keeps {name} scalar on {_host_cpu()} (cost model)",
                                              strict=False))
    assert _packed(_fresh_asm(getattr(H, name), *_pass_args(name))) >= 8


def test_a_hybrid_sweep_flies_in_fans_and_gives_the_rows_run_batch_gives(tmp_path):
    """run_sim.py sweep with model = "hybrid" and no telemetry flies its runs in hybrid fans
    (sim_core.studies.fan_runs); with telemetry kept they fly one by one in run_batch. The rows
    agree to 1e-9 relative (1 on the scale of angles and nautical miles): the end rows are the
    same bits, the downrange is computed from them by two routes (the whole track unwrapped, or
    the end point against the fan's unwrapped sample)."""
    from sim_core.studies.sweep import read_results, run_sweep, spec_from_dict

    doc = {"title": "mc_short", "base": _doc(**{"run.tf_s": 40.0}), "kind": "monte_carlo", "model": "hybrid",
           "monte_carlo": {"n": 3, "seed": 3, "dispersions": {"dispersion.density_scale": {"sigma": 0.05},
                                                               "dispersion.cl_scale": {"sigma": 0.03}}}}
    outcomes = {}
    for keep in (False, True):
        spec = spec_from_dict(dict(doc, save_telemetry=keep))
        out = tmp_path / ("batch" if keep else "fan")
        run_sweep(spec, out, serial=True, progress=False)
        outcomes[keep] = read_results(out / "results.csv")
    assert len(outcomes[False]) == len(outcomes[True]) == 3
    for f, b in zip(outcomes[False], outcomes[True]):
        for key, value in f.items():
            if isinstance(value, str) or key == "run_id":
                assert value == b[key], key
            else:
                scale = 1.0 if key.endswith(("_deg", "_nm")) else 0.0
                assert abs(value - b[key]) <= 1e-9 * max(abs(value), abs(b[key]), scale), (key, value, b[key])


def test_the_select_lookups_of_the_simd_passes_give_the_searches_bits():
    """fg1_fixed (segments picked by selects) against fg1 (a search), to the bit, on curves of 2
    to 16 points, at and between the breakpoints, beyond the ends and at NaN; the jets' torque
    with the mask's bits read in floating point against the jets' sums in jet order."""
    from sim_core.analog.dynamics import jet_torque
    from sim_core.dos.function_generator import fg1, fg1_fixed

    rng = np.random.default_rng(12)
    for n in (2, 3, 7, 16):
        xs = np.cumsum(rng.random(n) + 0.1) - 3.0
        ys = rng.standard_normal(n)
        mid = 0.5 * (xs[1:] + xs[:-1])
        for x in np.concatenate([xs, mid, xs + 1e-12, [xs[0] - 1.0, xs[-1] + 1.0, math.nan], rng.uniform(-4, 8, 50)]):
            a, b = fg1_fixed(x, xs, ys), fg1(x, xs, ys)
            assert a == b or (math.isnan(a) and math.isnan(b)), (n, x, a, b)
    moments, flow = rng.standard_normal((6, 3)), rng.random(6)
    for mask in range(64):
        want = [0.0, 0.0, 0.0, 0.0]
        for k in range(6):
            if mask >> k & 1:
                want = [want[0] + moments[k, 0], want[1] + moments[k, 1], want[2] + moments[k, 2], want[3] + flow[k]]
        assert jet_torque(mask, moments, flow) == tuple(want)
        assert jet_torque(float(mask), moments, flow) == tuple(want)


def test_the_function_generator_passes_give_fg_samples_bits():
    """The fan's function-generator sample (its SIMD segments and D-A passes and the lookups
    between them) against machine_kernel.fg_sample run on each column, as the one-run machine
    runs it: the same coefficients to the bit, with and without Howe's compensation, the
    pipeline and the converters, at and between the breakpoints, beyond the tables' ends and at
    NaN (its lerps are fused multiply-adds, as fg_sample's flags make them: a plain lerp fails
    this test)."""
    from sim_core import hybrid_fan as H
    from sim_core import machine_kernel as K
    from sim_core.jit import exact_kernel

    veh = prepare_run(_scenario(0, _doc(**{"run.tf_s": 2.0}))).machine.vehicle
    assert H.shared_breakpoints(veh.fg1_x, veh.fg2_x, veh.fg2_p)
    assert not H.shared_breakpoints(veh.fg1_x, veh.fg2_x + np.eye(4, 16), veh.fg2_p)

    @exact_kernel
    def one_by_one(n, A, howe, bits, pipeline, fg_s, fg1_x, fg1_y, fg2_x, fg2_p, fg2_y):
        y, dy, dy_prev, w, f, f_pending, inp, ap, sv, dos, c, out, dy_now, ada, att, law = H._views(A)
        for s in range(n):
            K.fg_sample(s, att[0, s], y, w, f, f_pending, dos, howe, bits, pipeline, fg_s, fg1_x, fg1_y, fg2_x,
                        fg2_p, fg2_y)

    rng = np.random.default_rng(5)
    n, fg_s = 64, 250.0 / 64000.0
    for trial in range(24):
        A = rng.standard_normal(H.N_FLAT)
        rows = A[:H.N_ROWS * H.LANES].reshape((H.N_ROWS, H.LANES))
        alpha_deg = rng.uniform(-10.0, 95.0, n)
        at_points = rng.random(n) < 0.2
        alpha_deg[at_points] = rng.choice(veh.fg1_x[0], at_points.sum())
        rows[H.O_ATT] = np.radians(alpha_deg)
        rows[H.O_Y + Y.Y_DE] = np.radians(rng.uniform(-50.0, 35.0, n))
        mach = rng.uniform(0.0, 30.0, n)
        at_points = rng.random(n) < 0.2
        mach[at_points] = rng.choice(veh.fg2_p[1], at_points.sum())
        rows[H.O_W + Y.W_MACH] = mach
        rows[H.O_DOS + K.D_LAST_ALPHA_DOT] = 0.1 * rng.standard_normal(n)
        rows[H.O_ATT, :2] = math.nan
        howe, bits, pipeline = bool(trial % 2), (0, 14, 10)[trial % 3], bool(trial // 2 % 2)
        want, got = A.copy(), A.copy()
        one_by_one(n, want, howe, bits, pipeline, fg_s, veh.fg1_x, veh.fg1_y, veh.fg2_x, veh.fg2_p, veh.fg2_y)
        half_codes = 2.0 ** (bits - 1) if bits > 0 else 1.0
        H._fg_segments_pass(n, got, howe, bits > 0, K.FS_ANGLE / half_codes, half_codes, fg_s,
                            tuple(veh.fg1_x[0]), tuple(veh.fg2_p[0]), tuple(veh.fg2_p[1]))
        H._fg_lookup_pass(n, got, veh.fg1_y, veh.fg2_y)
        H._fg_out_pass(n, got, pipeline, bits > 0, K.FS_COEFF / half_codes, half_codes)
        for row0 in (H.O_F, H.O_FP):
            block = slice(row0 * H.LANES, (row0 + Y.N_FG) * H.LANES)
            assert np.array_equal(got[block], want[block], equal_nan=True), (trial, row0, howe, bits, pipeline)


def test_segment_select_and_quantize_lsb_give_segment_and_quantize():
    """The fan's select forms of the function generator's search, and its converter with the lsb
    given, against the one-run machine's (fg1_points as the trim pass runs it: without fastmath)."""
    from sim_core.dos.function_generator import (fg1_fixed, fg1_points, segment, segment_curves, segment_points,
                                                 segment_select)
    from sim_core.dos.transfers import quantize, quantize_lsb
    from sim_core.jit import exact_kernel

    @exact_kernel
    def exact_fg1(x, xs, ys, p, q):
        return fg1_fixed(x, xs, ys), fg1_points(x, p, q)

    rng = np.random.default_rng(7)
    for n in (2, 3, 7, 16):
        xs = np.cumsum(rng.random(n) + 0.1) - 3.0
        ys = rng.standard_normal(n)
        mid = 0.5 * (xs[1:] + xs[:-1])
        for x in np.concatenate([xs, mid, xs + 1e-12, [xs[0] - 1.0, xs[-1] + 1.0, math.nan], rng.uniform(-4, 8, 50)]):
            i, f = segment(x, xs)
            forms = [segment_select(x, xs)]
            if n in (7, 16):
                forms.append((segment_curves if n == 7 else segment_points)(x, tuple(xs)))
            for k, g in forms:
                assert k == float(i) and (f == g or (math.isnan(f) and math.isnan(g))), (n, x, (i, f), (k, g))
            if n == 16:
                a, b = exact_fg1(x, xs, ys, tuple(xs), tuple(ys))
                assert a == b or (math.isnan(a) and math.isnan(b)), (x, a, b)
    for bits in (2, 10, 14):
        half_codes = 2.0 ** (bits - 1)
        for value in np.concatenate([rng.uniform(-10.0, 10.0, 200), [math.nan, 8.0, -8.0, 7.999, -8.001]]):
            a, b = quantize(value, 8.0, bits), quantize_lsb(value, 8.0 / half_codes, half_codes)
            assert a == b or (math.isnan(a) and math.isnan(b)), (bits, value, a, b)


def test_a_wide_fan_flies_every_column_and_gives_each_run_its_row_alone():
    """A fan of more than hybrid_fan.WIDE runs, whose SIMD passes compute all LANES columns (the
    unused ones copies of a run), gives each run the row it gets alone (a narrow fan, which
    computes its runs only) and run_batch's; a non-finite run ends alone there too, and the
    last run takes its column."""
    from sim_core import hybrid_fan as H

    n = H.WIDE + 8
    docs = [_doc(**{"run.tf_s": 30.0, "dispersion.density_scale": 1.0 + 0.004 * k,
                    "dispersion.cl_scale": 1.0 - 0.002 * k}) for k in range(n)]
    scenarios = [_scenario(i, d) for i, d in enumerate(docs)]
    runs = [prepare_run(sc) for sc in scenarios]
    runs[5].machine.y[Y.Y_Q] = math.nan
    wide = fly_hybrid_fan(runs)
    assert wide[5].end_reason == EndReason.NONFINITE
    for j in (0, 17, n - 1):
        alone = fly_hybrid_fan([scenarios[j]])[0]
        assert np.array_equal(wide[j].row, alone.row) and wide[j].peaks == alone.peaks, j
    _assert_same_as_batch(scenarios[n - 1], wide[n - 1])


def test_curves_without_shared_breakpoints_sample_through_fg_sample_per_run(monkeypatch):
    """A vehicle whose curves do not share their breakpoints has its function generator sampled
    by fg_sample per run in the scalar pass: the same rows (forced here on the shipped vehicle)."""
    from sim_core import hybrid_fan as H

    monkeypatch.setattr(H, "shared_breakpoints", lambda *tables: False)
    scenarios = [_scenario(i, _doc(**{"run.tf_s": 30.0, "dispersion.cl_scale": 1.0 + 0.01 * i})) for i in range(2)]
    for sc, end in zip(scenarios, fly_hybrid_fan(scenarios)):
        _assert_same_as_batch(sc, end)
