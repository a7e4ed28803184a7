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


@pytest.fixture(scope="module")
def fan_ends():
    scenarios = [_scenario(i, d) for i, d in enumerate(CASES.values())]
    return scenarios, fly_hybrid_fan(scenarios)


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


@pytest.mark.xfail(strict=True, reason="not yet vectorized: LLVM needs more run-time alias checks than the "
                   "512 sim_core/jit.py allows (one pointer per [quantity, run] row), and the attitude pass's "
                   "libm calls stay scalar; see the report of issue 12")
@pytest.mark.parametrize("name", ["_laws_pass", "_controls_pass"])
def test_the_step_passes_compile_to_simd_code(name):
    """The analog step over the runs (rates, laws, actuators, AB2) is meant to be SIMD loops:
    compiled afresh, they must hold packed double-precision instructions (as
    tests/digital/test_fan.py checks the 3-DOF fan's passes)."""
    import re

    import numba

    from sim_core import hybrid_fan as H
    captured = {}

    def spy(*args):
        captured["args"] = args
        return 0

    real = H.fly_fan_kernel
    H.fly_fan_kernel = spy
    try:
        H.fly_hybrid_fan([_scenario(i, _doc(**{"run.tf_s": 10.0})) for i in range(8)])
    finally:
        H.fly_fan_kernel = real
    code = real.py_func.__code__
    a = dict(zip(code.co_varnames[:code.co_argcount], captured["args"]))
    kernel = getattr(H, name)
    options = {k: v for k, v in kernel.targetoptions.items() if k != "nopython"}
    fresh = numba.njit(**{**options, "cache": False})(kernel.py_func)
    if name == "_laws_pass":
        fresh(8, a["ATT"], 0.0, 100.0, 5.0, a["Yf"], a["DY"], a["W"], a["F"], a["INP"], a["AP"], a["SV"],
              a["jet_moments"], a["jet_flow"], a["Cf"], a["OUT"], a["DOS"], a["CMD"])
    else:
        fresh(8, a["ATT"], a["CMD"], True, 0.001, a["Yf"], a["DY"], a["DYP"], a["INP"], a["AP"], a["OUT"], a["DOS"])
    asm = "\n".join(fresh.inspect_asm().values())
    packed = re.findall(r"\bv?(?:mul|add|sub|div|sqrt|fmadd\d*)pd\b", asm)
    assert len(packed) >= 8, f"{name}: {len(packed)} packed double instructions: the loop is not vectorized"
