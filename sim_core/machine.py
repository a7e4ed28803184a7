"""The HYDAC 2400 emulation as one object: the three sections' vectors and tables, set up from
a scenario, advanced by the kernel in sim_core/machine_kernel.py. The executive (mode control,
batch and real-time runners) drives it; it knows nothing of wall time."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sim_core import variables as C
from sim_core.analog import params as A
from sim_core.analog import state as Y
from sim_core.analog.attitude import dcm_from_aero_angles, dcm_from_euler, quaternion_from_dcm
from sim_core.digital import state as S
from sim_core.dos.modes import EndReason, Mode
from sim_core.digital.flight import alpha_program_arrays
from sim_core.dos.timing import FUNCTION_GENERATOR_TICKS, TICKS_PER_S
from sim_core import machine_kernel as K
from sim_core.machine_kernel import N_D, N_MC, run_machine
from sim_core.prepare import digital_setup
from sim_core.scenario import ASSETS_DIR, Scenario, read_toml
from sim_core.schemas.base import validate
from sim_core.schemas.control_law import RANGE_BANK_DEADBAND_NM, ControlLawFile, analog_parameters
from sim_core.units import FT_PER_NM, G0_FPS2
from sim_core.vehicle import FG2_CM, Vehicle

_CHUNK_ROWS = 4096


def trim_table(vehicle: Vehicle, alpha_deg=None):
    """delta_E that zeroes Cm at each alpha (the generator's Cm is linear between its 7 delta_E
    curves, so the root is exact for the stored table), clamped to the elevator's travel."""
    if alpha_deg is None:
        alpha_deg = vehicle.fg2_x[FG2_CM]
    de_curves = vehicle.fg2_p[FG2_CM]
    trims = []
    for a in alpha_deg:
        cm = np.array([np.interp(a, vehicle.fg2_x[FG2_CM], vehicle.fg2_y[FG2_CM, k]) for k in range(len(de_curves))])
        de = de_curves[0] if cm[0] < 0 else de_curves[-1]
        for k in range(len(de_curves) - 1):
            if (cm[k] >= 0.0 >= cm[k + 1]) or (cm[k] <= 0.0 <= cm[k + 1]):
                if cm[k] == cm[k + 1]:
                    de = de_curves[k]
                else:
                    de = de_curves[k] + (de_curves[k + 1] - de_curves[k]) * cm[k] / (cm[k] - cm[k + 1])
                break
        trims.append(min(vehicle.de_max_deg, max(vehicle.de_min_deg, de)))
    return np.ascontiguousarray(alpha_deg, dtype=float), np.array(trims)


def trfcs_path(name="trfcs") -> Path:
    """The control-law file: assets/NAME.toml for a bare name, a path (from the current folder) for
    a name ending in .toml."""
    return Path(name) if name.endswith(".toml") else ASSETS_DIR / f"{name}.toml"


def load_trfcs(name="trfcs"):
    """The control-law design (assets/NAME.toml, or a path ending in .toml) as (analog params dict,
    schedule, PWM period), checked against its schema (sim_core/schemas/control_law.py: every
    key it declares sets its analog parameter; an unknown or misspelt key is refused)."""
    path = trfcs_path(name)
    if not path.is_file():
        raise ValueError(f"control.trfcs: no control-law file {name!r} in assets/")
    doc = read_toml(path, "control-law file")
    law, errors = validate(ControlLawFile, doc)
    if errors:
        raise ValueError("\n".join(f"control-law file {path.name}: {line}" for line in errors))
    values = analog_parameters(law)
    sched = law.pitch.schedule
    ones, zeros = [1.0] * len(sched.v_fps), [0.0] * len(sched.v_fps)
    table = np.array([sched.v_fps, sched.alpha_ref, sched.alpha_min, sched.alpha_max,
                      sched.slow_gain_scale or ones, sched.guidance_gain_scale or ones,
                      sched.skip_lead_s or zeros, sched.skip_bank_scale or zeros,
                      sched.hdot_gain_scale or zeros, sched.cross_range_gain_scale or ones,
                      sched.guidance_long_gain_scale or sched.guidance_gain_scale or ones,
                      sched.range_bank_scale or zeros,
                      [x * FT_PER_NM for x in sched.range_bank_deadband_nm or [RANGE_BANK_DEADBAND_NM] * len(sched.v_fps)],
                      [x * FT_PER_NM for x in sched.profile_reserve_nm or zeros],
                      sched.range_bank_predicted_scale or sched.range_bank_scale or zeros,
                      sched.guidance_alpha_scale or sched.slow_gain_scale or ones],
                     dtype=float)
    return values, np.ascontiguousarray(table), law.jets.pwm_period_s


def machine_config(scenario: Scenario, pwm_s: float, min_pulse_s: float) -> np.ndarray:
    """Rates of the three sections for the scenario's fidelity, as the kernel's config vector."""
    mc = np.zeros(N_MC)
    analog = scenario.analog_ticks
    frame = scenario.frame_ticks
    ideal = scenario.fidelity == "ideal"
    # every 2 SM8, at the first analog step on or after each sample instant (every step if the
    # step is the longer); a step that does not divide 2 SM8 (1 ms) samples up to a step late
    fg = analog if ideal else max(analog, FUNCTION_GENERATOR_TICKS)
    mc[K.MC_ANALOG_TICKS] = analog
    mc[K.MC_FRAME_TICKS] = analog if ideal else frame
    mc[K.MC_FG_TICKS] = fg
    mc[K.MC_TELEMETRY_TICKS] = frame
    mc[K.MC_BITS] = 0 if ideal else scenario.converter_bits
    mc[K.MC_HOWE] = 1.0 if scenario.howe_compensation else 0.0
    mc[K.MC_PIPELINE] = 0.0 if ideal else 1.0
    pwm_ticks = max(analog, round(pwm_s * TICKS_PER_S / analog) * analog)
    mc[K.MC_PWM_TICKS] = pwm_ticks
    mc[K.MC_MIN_PULSE_TICKS] = min_pulse_s * TICKS_PER_S
    mc[K.MC_STOP_ALTITUDE_FT] = scenario.stop_altitude_ft
    mc[K.MC_STOP_VELOCITY_FPS] = scenario.stop_velocity_fps
    return mc


class HybridMachine:
    """The three sections with their vectors, at initial condition after construction."""

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.setup = digital_setup(scenario)
        vehicle = self.setup.vehicle
        self.vehicle = vehicle
        trfcs_values, self.sched, pwm_s = load_trfcs(scenario.control.get("trfcs", "trfcs"))
        # the TRFCS's alpha program alpha_ref(V), for the predictor's fan (read-only, made once)
        self.alpha_program = alpha_program_arrays(self.sched[0], self.sched[1])
        self.ap = np.zeros(A.N_AP)
        for index, value in trfcs_values.items():
            self.ap[index] = value
        if not scenario.control.get("guidance", True):
            self.ap[A.AP_K_DR] = self.ap[A.AP_K_CR] = 0.0
        d = math.radians
        for index, value in (
            (A.AP_IXX, vehicle.ixx_slug_ft2), (A.AP_IYY, vehicle.iyy_slug_ft2), (A.AP_IZZ, vehicle.izz_slug_ft2),
            (A.AP_S_FT2, vehicle.s_ft2), (A.AP_B_FT, vehicle.b_ft), (A.AP_C_FT, vehicle.c_ft),
            (A.AP_MASS_SLUG, vehicle.mass_slug), (A.AP_CL_DR, vehicle.cl_dr_per_rad),
            (A.AP_CN_DR, vehicle.cn_dr_per_rad), (A.AP_DE_MIN, d(vehicle.de_min_deg)),
            (A.AP_DE_MAX, d(vehicle.de_max_deg)), (A.AP_DA_MAX, d(vehicle.da_max_deg)),
            (A.AP_DR_MAX, d(vehicle.dr_max_deg)), (A.AP_DE_RATE, d(vehicle.de_rate_max_deg_s)),
            (A.AP_DA_RATE, d(vehicle.da_rate_max_deg_s)), (A.AP_DR_RATE, d(vehicle.dr_rate_max_deg_s)),
            (A.AP_G0_FPS2, G0_FPS2),
        ):
            self.ap[index] = value
        if self.ap[A.AP_DE_RATE] <= 0.0:  # a body without surfaces: the actuators never move
            self.ap[A.AP_DE_RATE] = self.ap[A.AP_DA_RATE] = self.ap[A.AP_DR_RATE] = 0.0
        self.trim_alpha_deg, self.trim_de_deg = trim_table(vehicle)
        self.mc = machine_config(scenario, pwm_s, vehicle.jet_min_pulse_s)
        self.jet_moments = np.ascontiguousarray(vehicle.jet_moment_ft_lbf)
        self.jet_flow = np.ascontiguousarray(vehicle.jet_mass_flow_slug_s)

        self.y = np.zeros(Y.N_Y)
        self.dy = np.zeros(Y.N_Y)
        self.dy_prev = np.zeros(Y.N_Y)
        self.w = np.zeros(Y.N_WORDS)
        self.f = np.zeros(Y.N_FG)
        self.f_pending = np.zeros(Y.N_FG)
        self.inp = np.zeros(Y.N_INPUTS)
        self.dos = np.zeros(N_D)
        self.c = np.zeros((3, 3))
        self.out = np.zeros(Y.N_OUT)
        self.scratch = np.zeros(C.N_CHANNELS)
        self.dwork = np.zeros((6, S.N_STATE))
        self.daux = np.zeros(S.N_AUX)
        self.tick = 0
        self.started = 0
        self._initial_analog_state()
        self._initial_inputs()

    # -- initial conditions -------------------------------------------------------------------
    def _initial_analog_state(self):
        ic = self.scenario.initial
        # flight path and heading of the relative velocity at IC (seed conventions)
        gamma, sigma = math.radians(ic.flight_path_deg), math.radians(ic.heading_deg)
        if ic.attitude_from_euler:
            dcm_from_euler(math.radians(ic.theta_deg), math.radians(ic.phi_deg), math.radians(ic.psi_deg), self.c)
        else:
            dcm_from_aero_angles(math.radians(ic.alpha_deg), math.radians(ic.beta_deg), math.radians(ic.bank_deg),
                                 gamma, sigma, self.c)
        q = np.zeros(4)
        quaternion_from_dcm(self.c, q)
        y = self.y
        y[Y.Y_Q0:Y.Y_Q3 + 1] = q
        y[Y.Y_P], y[Y.Y_Q], y[Y.Y_R] = (math.radians(ic.p_dps), math.radians(ic.q_dps), math.radians(ic.r_dps))
        y[Y.Y_GAMMA], y[Y.Y_SIGMA] = gamma, sigma
        de0 = np.interp(ic.alpha_deg, self.trim_alpha_deg, self.trim_de_deg) if self.ap[A.AP_DE_RATE] > 0 else 0.0
        y[Y.Y_DE] = math.radians(de0)
        y[Y.Y_PROPELLANT] = self.vehicle.jet_propellant_slug
        y[Y.Y_MU_CMD] = math.radians(ic.bank_deg)
        y[Y.Y_LD_RATIO] = 1.0  # the L/D estimate starts at the onboard tables' own

    def _initial_inputs(self):
        ctl = self.scenario.control
        inp = self.inp
        inp[Y.I_CONTROL_MODE] = Y.CONTROL_MODES[ctl.get("mode", "auto")]
        inp[Y.I_FIXED_ALPHA] = math.radians(ctl.get("alpha_deg", self.scenario.initial.alpha_deg))
        inp[Y.I_FIXED_BANK] = math.radians(ctl.get("bank_deg", self.scenario.initial.bank_deg))
        inp[Y.I_TDOT_CMD_R_S] = ctl.get("tdot_cmd_R_s", 0.0)
        inp[Y.I_BANK_TRIM] = math.radians(ctl.get("bank_trim_deg", 0.0))
        inp[Y.I_TDOT_SENSOR_BIAS_R_S] = self.scenario.tdot_sensor_bias_R_s

    # -- operation ----------------------------------------------------------------------------
    @property
    def t_s(self):
        return self.tick / TICKS_PER_S

    def operate(self, end_tick, rows, first_row=0, mode=Mode.OP):
        """Run the kernel to end_tick (or a stop). Returns (rows written, EndReason)."""
        st = self.setup
        n, reason, self.tick, self.started = run_machine(
            self.tick, end_tick, self.mc, st.state, st.inputs, st.params, self.dwork, self.daux,
            st.atm_h0_ft, st.atm_dh_ft, st.atm_columns, self.vehicle.fg1_x, self.vehicle.fg1_y,
            self.vehicle.fg2_x, self.vehicle.fg2_p, self.vehicle.fg2_y,
            st.profile_v_fps, st.profile_rtg_ft, st.profile_crtg_ft,
            self.y, self.dy, self.dy_prev, self.w, self.f, self.f_pending, self.inp, self.ap, self.sched,
            self.trim_alpha_deg, self.trim_de_deg, self.jet_moments, self.jet_flow, self.dos, self.c, self.out,
            self.scratch, rows, first_row, float(int(mode)), self.started)
        return n, EndReason(reason)

    def fly(self, end_tick=None):
        """Operate to the end of the run, collecting the telemetry rows. Returns (rows, reason)."""
        end_tick = self.scenario.end_tick + 1 if end_tick is None else end_tick
        chunks = []
        while True:
            rows = np.zeros((_CHUNK_ROWS, C.N_CHANNELS))
            n, reason = self.operate(end_tick, rows)
            chunks.append(rows[:n])
            if reason != EndReason.BUFFER_FULL:
                return np.concatenate(chunks), reason
