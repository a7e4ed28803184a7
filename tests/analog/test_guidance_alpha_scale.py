"""The temperature-rate command's bias and its own alpha authority (sim_core/analog/trfcs.py
`tdot_command_bias`, `schedule_values`, `pitch_command`; schedule guidance_alpha_scale): the
down-range loop's bias (or the pilot's command) acts on alpha through the slow path's gain times
guidance_alpha_scale(V), apart from the skip damper's slow_gain_scale(V) (docs/trfcs_design.md,
"The damper apart"). The kernels are called directly: the values in, the schedule and alpha out."""

import math
import tomllib

import numpy as np

from sim_core.analog import params as A
from sim_core.analog import state as Y
from sim_core.analog import trfcs as T
from sim_core.machine import load_trfcs, trfcs_path
from sim_core.units import FT_PER_NM
from tests.analog.law_files import shipped_law_without_schedules

K_DR_R_S_PER_NM = 0.0075
K_SLOW_DEG_PER_R_S = 40.0
BIAS_MAX_R_S = 1.5


def _arrays(v_fps, dr_nm, mode=Y.CONTROL_AUTO):
    y, w = np.zeros((Y.N_Y, 1)), np.zeros((Y.N_WORDS, 1))
    ap, inp, sv = np.zeros((A.N_AP, 1)), np.zeros((Y.N_INPUTS, 1)), np.zeros((T.N_SV, 1))
    w[Y.W_V_FPS, 0] = v_fps
    w[Y.W_DR_ERR_FT, 0] = dr_nm * FT_PER_NM
    w[Y.W_TS_R, 0] = 3000.0
    w[Y.W_QBAR_PSF, 0] = 50.0
    ap[A.AP_K_DR, 0] = K_DR_R_S_PER_NM / FT_PER_NM
    ap[A.AP_TDOT_BIAS_MAX, 0] = BIAS_MAX_R_S
    ap[A.AP_K_ALPHA_TDOT_SLOW, 0] = math.radians(K_SLOW_DEG_PER_R_S)
    ap[A.AP_TS_GUIDANCE_LIMIT_R, 0] = 3725.0
    ap[A.AP_TS_GUIDANCE_FADE_R, 0] = 150.0
    ap[A.AP_QBAR_LIMIT_PSF, 0] = 120.0
    ap[A.AP_RESERVE_LD_SPAN, 0] = 0.05
    ap[A.AP_NZ_LIMIT_G, 0] = 10.0
    ap[A.AP_TAU_TDOT_SLOW_S, 0] = 15.0
    y[Y.Y_LD_RATIO, 0] = 1.0  # no reserve: the bias is the error's alone
    inp[Y.I_CONTROL_MODE, 0] = mode
    return y, w, ap, inp, sv


def test_the_bias_acts_through_the_guidance_schedule_not_the_dampers():
    _, table, _ = load_trfcs("trfcs")
    doc = tomllib.loads(trfcs_path("trfcs").read_text())["pitch"]["schedule"]
    for v_fps, dr_nm in ((15500.0, 20.0), (17000.0, -30.0), (12500.0, 500.0)):
        y, w, ap, inp, sv = _arrays(v_fps, dr_nm)
        T.schedule_values(y, w, inp, ap, table, sv, 0)
        side = "guidance_gain_scale" if dr_nm >= 0.0 else "guidance_long_gain_scale"
        bias = np.clip(K_DR_R_S_PER_NM * np.interp(v_fps, doc["v_fps"], doc[side]) * dr_nm, -BIAS_MAX_R_S, BIAS_MAX_R_S)
        want = math.radians(K_SLOW_DEG_PER_R_S) * np.interp(v_fps, doc["v_fps"], doc["guidance_alpha_scale"]) * bias
        assert math.isclose(sv[T.SV_GUIDANCE_ALPHA, 0], want, rel_tol=1e-12), v_fps
    # the shipped file cuts the damper below the guidance's authority at 14,000-17,000 ft/s
    assert np.interp(15500.0, doc["v_fps"], doc["slow_gain_scale"]) < np.interp(15500.0, doc["v_fps"], doc["guidance_alpha_scale"])


def test_alpha_moves_by_what_the_bias_is_worth():
    _, table, _ = load_trfcs("trfcs")
    y, w, ap, inp, sv = _arrays(15500.0, 0.0)
    T.schedule_values(y, w, inp, ap, table, sv, 0)
    sv[T.SV_ALPHA_MIN, 0], sv[T.SV_ALPHA_MAX, 0] = math.radians(-90.0), math.radians(90.0)  # no clamp
    sv[T.SV_GLIDE_RATE, 0] = -1.0e-4  # the reference (the test's ap holds no glide constants)
    on_profile, _ = T.pitch_command(y, w, inp, ap, sv, 1.0, 0.0, 0)
    sv[T.SV_GUIDANCE_ALPHA, 0] = math.radians(3.0)
    short, _ = T.pitch_command(y, w, inp, ap, sv, 1.0, 0.0, 0)
    assert math.isclose(math.degrees(on_profile - short), 3.0, rel_tol=1e-9)


def test_the_pilots_command_is_the_bias_in_manual_and_none_in_fixed():
    _, table, _ = load_trfcs("trfcs")
    doc = tomllib.loads(trfcs_path("trfcs").read_text())["pitch"]["schedule"]
    y, w, ap, inp, sv = _arrays(15500.0, 200.0, mode=Y.CONTROL_MANUAL)
    inp[Y.I_TDOT_CMD_R_S, 0] = -0.5  # slower heating: alpha up
    T.schedule_values(y, w, inp, ap, table, sv, 0)
    want = math.radians(K_SLOW_DEG_PER_R_S) * np.interp(15500.0, doc["v_fps"], doc["guidance_alpha_scale"]) * -0.5
    assert math.isclose(sv[T.SV_GUIDANCE_ALPHA, 0], want, rel_tol=1e-12)
    inp[Y.I_CONTROL_MODE, 0] = Y.CONTROL_FIXED
    T.schedule_values(y, w, inp, ap, table, sv, 0)
    assert sv[T.SV_GUIDANCE_ALPHA, 0] == 0.0


def test_a_file_without_the_schedule_gives_the_guidance_the_dampers_scale(tmp_path):
    _, table, _ = load_trfcs(str(shipped_law_without_schedules(tmp_path, "guidance_alpha_scale")))
    assert np.array_equal(table[15], table[4])  # guidance_alpha_scale's row = slow_gain_scale's
