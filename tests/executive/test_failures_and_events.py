"""Instructor failures in a nominal hybrid entry, a pilot's manual recovery, and the [[events]]
of a scenario (parsing and refusals)."""

from __future__ import annotations

import numpy as np
import pytest

from sim_core import variables as C
from sim_core.batch import run_batch
from sim_core.dos.modes import Mode
from sim_core.executive import Executive
from sim_core.scenario import ScenarioError, scenario_from_dict
from tests.executive.common import SHORT_3DOF, doc, nominal_doc, ticks

TS_LIMIT = C.BY_NAME["Ts_R"].limit_max
NZ_LIMIT = 3.0
QBAR_LIMIT = 400.0

# Measured with assets/trfcs.toml (guidance_wild at 100 s of `nominal`): peak Ts 3600 R, nz 2.35 g,
# qbar 170 psf; the healthy entry peaks at Ts 3508 R. The TRFCS filters the guidance: its bias
# fades near the temperature limit, f3 judges the heating against the unbiased reference, the
# nz limiter pulls alpha down above 2 g.


@pytest.fixture(scope="module")
def wild_run():
    return run_batch(scenario_from_dict(nominal_doc(events=[{"t_s": 100.0, "failure": "guidance_wild"}])))


def test_guidance_wild_stays_within_temperature_and_load_limits(wild_run):
    peaks = wild_run.summary["peaks"]
    figures = {k: round(peaks[k]["value"], 2) for k in ("Ts_R", "nz_g", "qbar_psf")}
    print("guidance_wild peaks:", figures)
    assert peaks["Ts_R"]["value"] < TS_LIMIT, figures
    assert peaks["nz_g"]["value"] < NZ_LIMIT, figures
    assert peaks["qbar_psf"]["value"] < QBAR_LIMIT, figures


def test_guidance_wild_is_applied_and_flies_to_the_end(wild_run):
    ex = wild_run.executive
    fail = next(e for e in ex.entries if e["type"] == "failure")
    assert fail["tick"] == ticks(100.0) and fail["failure"] == "guidance_wild"
    assert wild_run.summary["end_reason"] in ("end_of_entry_velocity", "stop_altitude")
    assert wild_run.summary["peaks"]["qbar_psf"]["value"] < QBAR_LIMIT
    nominal = run_batch(scenario_from_dict(nominal_doc()))
    # the hard-over guidance flies a different trajectory: it misses the target by far
    assert abs(wild_run.summary["final"]["dr_err_nm"]) > 100 * max(1.0, abs(nominal.summary["final"]["dr_err_nm"]))


# the manual recovery: guidance fails hard-over at 100 s; at 130 s the pilot switches to manual
# and, every 5 s of flight, sets the temperature-rate command and the bank trim from the range
# errors on the panel's meters (the gains a pilot would learn: those of the automatic loop)
PILOT_PERIOD_S = 5.0
DR_BOUND_NM = 35.0  # the TAEM-capture bound of the dispersed automatic entries; measured 30 nm
CR_BOUND_NM = 5.0


def test_manual_recovery_nulls_the_range_errors():
    ex = Executive(scenario_from_dict(nominal_doc()))
    ex.press("OP")
    ex.advance_until(ticks(100.0))
    ex.set_failure("guidance_wild")
    ex.advance_until(ticks(130.0))
    ex.set_control("manual")
    while ex.mode == Mode.OP:
        row = ex.snapshot()
        # he leaves the first pull-out (its bottom at 23,300 ft/s) to the TRFCS, as pilots were taught,
        # and takes the range from 23,000 ft/s on. Waiting to 21,000 ft/s was enough before the tenth
        # session's skip bank, which holds its bank through a level glide down to 20,000 ft/s: the
        # vehicle is then 216 nm short, and this proportional program overshoots to 50 nm long at the
        # end (14 nm with the ninth session's law). From 23,000: 1.7 nm (ninth session's law: 2.3)
        if row[C.CH_V_FPS] < 23_000.0:
            ex.set_input("tdot_cmd_R_s", float(np.clip(0.0075 * row[C.CH_DR_ERR_NM], -1.5, 1.5)))
            ex.set_input("bank_trim_deg", float(np.clip(0.5 * row[C.CH_CR_ERR_NM], -60.0, 60.0)))
        ex.advance_until(ex.tick + ticks(PILOT_PERIOD_S))
    final = ex.telemetry()[-1]
    dr, cr = final[C.CH_DR_ERR_NM], final[C.CH_CR_ERR_NM]
    print(f"manual recovery: final DR_E {dr:.2f} nmi, CR_E {cr:.2f} nmi at t = {final[C.CH_T_S]:.0f} s")
    assert ex.end_reason.name in ("VELOCITY", "GROUND")
    assert abs(dr) < DR_BOUND_NM and abs(cr) < CR_BOUND_NM
    moves = [e for e in ex.entries if e["type"] == "input"]
    assert len(moves) > 50 and all(e["tick"] % ticks(1.0) == 0 for e in moves)  # at frame boundaries


def test_guidance_frozen_holds_the_errors_it_froze_at():
    r = run_batch(scenario_from_dict(doc(tf_s=30.0, events=[{"t_s": 10.0, "failure": "guidance_frozen"}])))
    fail = next(e for e in r.executive.entries if e["type"] == "failure")
    row9 = r.rows[9]  # the words at the failure are the last frame's: the row at 9 s
    assert fail["frozen_dr_ft"] == pytest.approx(row9[C.CH_DR_ERR_NM] * 6076.11549, rel=1e-3)


# ---------------------------------------------------------------------------------- parsing

BAD_EVENTS = [
    ("no_time", [{"button": "HOLD"}], "events[0].t_s: missing"),
    ("two_actions", [{"t_s": 1.0, "button": "DUMP", "control": "manual"}], "events[0]: give exactly one"),
    ("unknown_button", [{"t_s": 1.0, "button": "GO"}], "events[0].button"),
    ("unknown_key", [{"t_s": 1.0, "button": "DUMP", "colour": 1}], "events[0].colour: unknown key"),
    ("jet_missing", [{"t_s": 1.0, "failure": "jet_stuck_on"}], "events[0].jet: missing"),
    ("jet_7", [{"t_s": 1.0, "failure": "jet_failed_off", "jet": 7}], "events[0].jet"),
    ("value_missing", [{"t_s": 1.0, "input": "tdot_cmd_R_s"}], "events[0].value: missing"),
    ("value_nan", [{"t_s": 1.0, "input": "tdot_cmd_R_s", "value": float("nan")}], "events[0].value"),
    ("past_tf", [{"t_s": 99.0, "button": "DUMP"}], "events[0].t_s: must be <= 20"),
    ("left_in_hold", [{"t_s": 1.0, "button": "HOLD"}], "left stopped (HOLD)"),
    ("hold_s_not_hold", [{"t_s": 1.0, "button": "OP", "hold_s": 3.0}], "hold_s"),
]


@pytest.mark.parametrize("events, message", [c[1:] for c in BAD_EVENTS], ids=[c[0] for c in BAD_EVENTS])
def test_bad_events_are_refused_before_the_run(events, message):
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(doc(events=events))
    assert message in str(info.value)


def test_analog_events_refused_for_the_3dof_model():
    with pytest.raises(ScenarioError, match="3dof"):
        scenario_from_dict(doc(base=SHORT_3DOF, events=[{"t_s": 1.0, "control": "manual"}]))


def test_events_sorted_by_time_file_order_kept():
    sc = scenario_from_dict(doc(events=[{"t_s": 5.0, "button": "DUMP"}, {"t_s": 2.0, "hold_s": 1.0},
                                        {"t_s": 5.0, "button": "TS"}]))
    assert [(e["t_s"], e["button"]) for e in sc.events] == [(2.0, "HOLD"), (5.0, "DUMP"), (5.0, "TS")]


def test_a_refused_event_is_reported_and_the_run_goes_on():
    seen = []
    r = run_batch(scenario_from_dict(doc(tf_s=6.0, events=[{"t_s": 2.0, "button": "TRA"}])),
                  on_refused=lambda ev, exc: seen.append(str(exc)))
    assert seen and "TRA refused in OP" in seen[0]
    assert r.summary["end_reason"] == "tf" and r.summary["events"]["refused"][0]["event"] == 0


def test_full_headless_flight_ic_op_hold_dump_op_ts_tf():
    r = run_batch(scenario_from_dict(doc(tf_s=15.0, events=[
        {"t_s": 4.0, "button": "HOLD"}, {"t_s": 4.0, "button": "DUMP"}, {"t_s": 4.0, "button": "OP"},
        {"t_s": 6.0, "button": "TS"}, {"t_s": 8.0, "button": "DUMP"}, {"t_s": 9.0, "button": "TS"}])))
    buttons = [(e["button"], e["mode_before"], e["mode_after"], e["t_s"]) for e in r.executive.entries
               if e["type"] == "button"]
    assert buttons == [("TYTI", "IC", "IC", 0.0), ("OP", "IC", "OP", 0.0), ("HOLD", "OP", "HOLD", 4.0),
                       ("OP", "HOLD", "OP", 4.0), ("TS", "OP", "OP", 6.0), ("TS", "OP", "OP", 9.0)]
    dumps = [(e["mode"], e["t_s"]) for e in r.executive.entries if e["type"] == "dump"]
    assert dumps == [("HOLD", 4.0), ("OP", 8.0)]
    assert r.executive.entries[-1]["type"] == "end" and r.summary["end_reason"] == "tf"
    assert r.rows[-1, C.CH_T_S] == 15.0
