"""The summary's end-of-entry verdict on the target (sim_core/telemetry.py, target_outcome): the
issue-11 bounds (<= 10 nm to go, <= 2 nm cross range) and, when missed, the reason in words.
Synthetic last rows: no flight needed."""

import types

import numpy as np

from sim_core import variables as C
from sim_core.telemetry import TARGET_CROSS_NM, TARGET_RANGE_NM, target_outcome


def _last(rtg_nm, crtg_nm, v_fps=2500.0, dr_err_nm=0.0, heading_err_deg=0.0):
    row = np.zeros(len(C.CHANNEL_NAMES))
    row[C.CH_RTG_NM], row[C.CH_CRTG_NM], row[C.CH_V_FPS], row[C.CH_DR_ERR_NM] = rtg_nm, crtg_nm, v_fps, dr_err_nm
    row[C.CH_HEADING_ERR_DEG] = heading_err_deg
    return row


AUTO = types.SimpleNamespace(model="hybrid", control={"mode": "auto"})


def test_inside_both_bounds_is_reached():
    out = target_outcome(AUTO, _last(TARGET_RANGE_NM - 0.1, -(TARGET_CROSS_NM - 0.1)), "end_of_entry_velocity")
    assert out["reached"] is True and out["reason"].startswith("reached")


def test_a_short_entry_says_how_short_and_why():
    out = target_outcome(AUTO, _last(753.6, 0.1, dr_err_nm=-700.0), "end_of_entry_velocity")
    assert out["reached"] is False
    assert "754 nm short" in out["reason"] and "energy did not reach the target" in out["reason"]
    assert out["rtg_nm"] == 753.6


def test_each_bound_alone_misses():
    assert not target_outcome(AUTO, _last(0.0, TARGET_CROSS_NM + 0.5), "end_of_entry_velocity")["reached"]
    # the range to go is a distance: past the target, the target lies behind (heading error > 90 deg)
    long = target_outcome(AUTO, _last(TARGET_RANGE_NM + 5.0, 0.0, heading_err_deg=170.0), "end_of_entry_velocity")
    assert not long["reached"] and "15 nm past the target" in long["reason"] and "more energy" in long["reason"]


def test_the_reason_names_what_ended_the_run_or_the_mode():
    assert "stop_altitude" in target_outcome(AUTO, _last(400.0, 0.0), "stop_altitude")["reason"]
    fixed = types.SimpleNamespace(model="hybrid", control={"mode": "fixed"})
    assert "control mode fixed" in target_outcome(fixed, _last(400.0, 0.0), "end_of_entry_velocity")["reason"]
