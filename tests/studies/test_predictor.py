"""The predictor (issue 7 item 2): fast-time fly-ahead over a fan of banks from a live state.

Bank 0 from a state must land where a full 3dof run from that state lands. The predictor
flies its fan in one vectorized flight (sim_core.digital.fan) and the runs fly fly_digital:
the same equations from the same state and clock, which agree to 1e-9 relative and to the
frame (tests/digital/test_fan.py says why). Another alpha, a shifted clock or a mutated state
moves a landing point by far more than that; the end frame must be the same one exactly.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from sim_core import variables as C
from sim_core.batch import run_batch
from sim_core.digital import state as S
from sim_core.digital.flight import ALPHA_HELD, fly_digital
from sim_core.dos.modes import EndReason
from sim_core.dos.timing import TICKS_PER_S
from sim_core.prepare import digital_setup
from sim_core.scenario import scenario_from_dict
from sim_core.studies.predictor import predict_from_setup
from tests.studies.test_sweep import BASE


def _lands_at(point, row):
    """A landing point at a telemetry row: the same frame, the same place to 1e-9."""
    assert point.t_s == row[C.CH_T_S]
    assert point.lat_deg == pytest.approx(row[C.CH_LAT_DEG], rel=1e-9, abs=1e-9)
    assert point.lon_deg == pytest.approx(row[C.CH_LON_DEG], rel=1e-9, abs=1e-9)
    assert point.h_ft == pytest.approx(row[C.CH_H_FT], rel=1e-9)
    return True


def _scenario(bank_deg=0.0):
    doc = copy.deepcopy(BASE)
    doc["initial"]["bank_deg"] = bank_deg
    return scenario_from_dict(doc)


def test_bank_zero_from_the_start_equals_the_3dof_run():
    sc = _scenario()
    setup = digital_setup(sc)
    x0, u0 = setup.state.copy(), setup.inputs.copy()
    pred = predict_from_setup(setup, sc, banks_deg=(-30.0, 0.0, 30.0))
    assert np.array_equal(setup.state, x0) and np.array_equal(setup.inputs, u0)  # nothing mutated
    end = run_batch(sc).rows[-1]
    p0 = pred.fan[1]
    assert _lands_at(p0, end)
    assert pred.current == p0  # the current controls are bank 0: the same column of the same fan
    assert pred.fan[0].lat_deg > 0.0 > pred.fan[2].lat_deg  # left bank north, right bank south


def test_mid_flight_prediction_equals_the_rest_of_the_run():
    """Fly 600 s, then predict: bank 0 lands where the uninterrupted bank-0 run lands, and the
    current controls (bank 20 deg, set at 600 s) land where a run that banks at 600 s lands."""
    sc = _scenario()
    setup = digital_setup(sc)
    x, u, p = setup.state.copy(), setup.inputs.copy(), setup.params
    tables = setup.flight_tables()
    rows = np.zeros((2000, C.N_CHANNELS))
    work, aux = np.zeros((6, S.N_STATE)), np.zeros(S.N_AUX)
    t_split = 600 * TICKS_PER_S
    _, _, tick = fly_digital(x, u, p, 0, sc.frame_ticks, t_split, sc.stop_altitude_ft, sc.stop_velocity_fps,
                             *tables, rows, 1, work, aux, ALPHA_HELD, ALPHA_HELD)
    assert tick == t_split
    u_now = u.copy()
    u_now[S.U_MU_RAD] = math.radians(20.0)
    pred = predict_from_setup(setup, sc, x=x, u=u_now, tick=tick, banks_deg=(0.0,))
    end = run_batch(sc).rows[-1]
    assert _lands_at(pred.fan[0], end)
    # the same manoeuvre flown by the kernel straight through
    x2, u2 = x.copy(), u_now.copy()
    last = None
    while True:
        n, reason, tick2 = fly_digital(x2, u2, p, tick, sc.frame_ticks, sc.end_tick, sc.stop_altitude_ft,
                                       sc.stop_velocity_fps, *tables, rows, 0, work, aux, ALPHA_HELD,
                                       ALPHA_HELD)
        last = rows[n - 1].copy()
        tick = tick2
        if int(reason) != int(EndReason.BUFFER_FULL):
            break
    assert _lands_at(pred.current, last)
    assert pred.current.lat_deg < 0.0  # a right bank turns the eastward entry south


def _fly_rows(sc, setup, program):
    x, u, p = setup.state.copy(), setup.inputs.copy(), setup.params
    tables = setup.flight_tables()
    rows = np.zeros((4000, C.N_CHANNELS))
    work, aux = np.zeros((6, S.N_STATE)), np.zeros(S.N_AUX)
    n, reason, _ = fly_digital(x, u, p, 0, sc.frame_ticks, sc.end_tick, sc.stop_altitude_ft, sc.stop_velocity_fps,
                               *tables, rows, 1, work, aux, *program)
    assert int(reason) != int(EndReason.BUFFER_FULL)
    return rows[1:n]


def test_alpha_program_sets_every_frame_from_its_starting_speed():
    """An alpha program of relative speed (here the TRFCS's alpha_ref(V)): every frame flies
    the program's alpha at the speed the frame starts with, i.e. at the previous row's V. The
    reference is numpy.interp on the same points (linear, ends held), independent of the DOS
    function generator the kernel uses; 1e-9 deg allows for the degree-radian round trip."""
    from sim_core.digital.flight import alpha_program_arrays
    from sim_core.machine import load_trfcs

    _, sched, _ = load_trfcs("trfcs")
    program = alpha_program_arrays(sched[0], sched[1])
    sc = _scenario()
    rows = _fly_rows(sc, digital_setup(sc), program)
    v, alpha = rows[:, C.CH_V_FPS], rows[:, C.CH_ALPHA_DEG]
    np.testing.assert_allclose(alpha[1:], np.interp(v[:-1], *program), rtol=0.0, atol=1e-9)
    assert np.ptp(alpha) > 5.0  # the program really moved alpha over the entry
    # a flat program at the held alpha is the held flight, to the bit
    held = _fly_rows(sc, digital_setup(sc), (ALPHA_HELD, ALPHA_HELD))
    a0 = held[0, C.CH_ALPHA_DEG]
    flat = _fly_rows(sc, digital_setup(sc), alpha_program_arrays([0.0, 1.0e5], [a0, a0]))
    np.testing.assert_array_equal(flat[:, C.CH_LAT_DEG], held[:, C.CH_LAT_DEG])
    # and the predictor flies it: bank 0 with the program lands where the kernel run lands
    pred = predict_from_setup(digital_setup(sc), sc, banks_deg=(0.0,), alpha_program=program)
    assert _lands_at(pred.fan[0], rows[-1])
    assert pred.fan[0].alpha_deg == pytest.approx(np.interp(rows[0, C.CH_V_FPS], *program), abs=0.5)


def test_alpha_program_refuses_bad_points():
    from sim_core.digital.flight import alpha_program_arrays

    for v, a in (([1.0], [30.0]), ([2.0, 1.0], [30.0, 40.0]), ([1.0, 2.0], [30.0])):
        with pytest.raises(ValueError, match="alpha program"):
            alpha_program_arrays(v, a)
