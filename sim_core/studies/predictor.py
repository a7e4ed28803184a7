"""The predictor display's computation (issue 7 item 2; Howe, seed 000: repetitive fast-time
runs "can drive a predictor display"): from the digital section's current state, fly ahead in
fast time over a fan of bank angles, and with the current controls, and return where each
lands. Alpha is either held as it is now or flown to an alpha program of relative speed (the
TRFCS's velocity schedule alpha_ref(V), what the automatic system flies about).

It is a pure function of the state vector, inputs and parameters of ``sim_core.prepare``
(``DigitalSetup``) and of the frame clock: it copies what it is given, so the live simulation
it is called from is untouched. The live server that will call it (issue 5) does not exist
yet; ``predict_from_setup`` is the entry point for tests and studies.

The fan flies in one vectorized flight (sim_core.digital.fan, the sweeps' engine), the same
equations as ``run_batch``'s 3dof runs (``fly_digital``) to 1e-9 relative: with alpha held,
bank 0 from a state lands where the 3dof run from that state lands. A landing point is the
last frame's state (the start state itself if the clock is already at the end).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim_core import variables as C
from sim_core.digital import state as S
from sim_core.digital.fan import fly_and_report
from sim_core.digital.flight import ALPHA_HELD
from sim_core.dos.modes import END_REASON_NAMES, EndReason
from sim_core.digital.translational import relative_speed_fps


@dataclass(frozen=True)
class LandingPoint:
    bank_deg: float
    alpha_deg: float
    t_s: float
    lat_deg: float
    lon_deg: float
    h_ft: float
    v_fps: float
    end_reason: str


@dataclass(frozen=True)
class Prediction:
    fan: tuple  # LandingPoint per bank of the fan, in the fan's order
    current: LandingPoint  # with the current controls (alpha, bank, beta as they are now)


def _point(row, reason, bank_deg, alpha_deg):
    return LandingPoint(bank_deg=float(bank_deg), alpha_deg=float(alpha_deg), t_s=float(row[C.CH_T_S]),
                        lat_deg=float(row[C.CH_LAT_DEG]), lon_deg=float(row[C.CH_LON_DEG]),
                        h_ft=float(row[C.CH_H_FT]), v_fps=float(row[C.CH_V_FPS]),
                        end_reason=END_REASON_NAMES.get(reason, reason.name.lower()))


def predict(x, u, p, tick, frame_ticks, end_tick, stop_altitude_ft, stop_velocity_fps,
            atm_h0_ft, atm_dh_ft, atm_columns, fg2_x, fg2_p, fg2_y,
            profile_v_fps, profile_rtg_ft, profile_crtg_ft, alpha_program_v_fps=ALPHA_HELD,
            alpha_program_deg=ALPHA_HELD, banks_deg=(-60.0, -45.0, -30.0, -15.0, 0.0, 15.0, 30.0, 45.0, 60.0)):
    """Landing points for each bank of ``banks_deg`` and for the current controls ``u``, flying
    from state ``x`` at ``tick`` with frames of ``frame_ticks`` until ``end_tick`` or the stop
    conditions; beta as in ``u``, alpha as in ``u`` when the program is empty (ALPHA_HELD), else
    alpha_program_deg(V) from frame to frame (sim_core.digital.flight.alpha_program_arrays).
    A landing point's alpha_deg is the alpha it starts with. ``x`` and ``u`` are not modified."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    u = np.ascontiguousarray(u, dtype=np.float64)
    tables = (float(atm_h0_ft), float(atm_dh_ft), atm_columns, fg2_x, fg2_p, fg2_y)
    profiles = (profile_v_fps, profile_rtg_ft, profile_crtg_ft)
    alpha_deg = math.degrees(u[S.U_ALPHA_RAD])
    if len(alpha_program_v_fps) >= 2:
        alpha_deg = float(np.interp(relative_speed_fps(x, p), alpha_program_v_fps, alpha_program_deg))
    # one fan: a column per bank, and the last one with the current controls
    banks = [float(b) for b in banks_deg]
    n = len(banks) + 1
    X = np.repeat(x[:, None], n, axis=1)
    U = np.repeat(u[:, None], n, axis=1)
    P = np.repeat(np.ascontiguousarray(p, dtype=np.float64)[:, None], n, axis=1)
    U[S.U_MU_RAD, :-1] = np.radians(banks)
    ends = fly_and_report(X, U, P, frame_ticks, end_tick, stop_altitude_ft, stop_velocity_fps, tables,
                          [profiles] * n, (alpha_program_v_fps, alpha_program_deg), start_tick=tick)
    points = [_point(end.row, EndReason(end.end_reason), bank, alpha_deg)
              for end, bank in zip(ends, banks + [math.degrees(u[S.U_MU_RAD])])]
    return Prediction(tuple(points[:-1]), points[-1])


def predict_from_setup(setup, scenario, x=None, u=None, tick=0, banks_deg=(-60.0, -30.0, 0.0, 30.0, 60.0),
                       alpha_program=(ALPHA_HELD, ALPHA_HELD)):
    """``predict`` with the tables and clock of a scenario's ``DigitalSetup``; x, u default to
    the setup's initial state and held inputs."""
    return predict(setup.state if x is None else x, setup.inputs if u is None else u, setup.params, tick,
                   scenario.frame_ticks, scenario.end_tick, scenario.stop_altitude_ft, scenario.stop_velocity_fps,
                   *setup.flight_tables(), *alpha_program, banks_deg=banks_deg)
