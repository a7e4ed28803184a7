"""The variable dictionary: every telemetry channel's name, unit, meaning, display range and
limits, in one place. The telemetry layout, the CSV header, the DUMP print-out, the recording
schema and the cockpit's meters all read this table, so they cannot drift apart.

Kernels address a telemetry row by the ``CH_*`` constants, which are checked against the table
at import (a mismatch is a programming error and fails at once).
"""

from dataclasses import dataclass, replace
from typing import Optional


@dataclass(frozen=True)
class Variable:
    name: str
    unit: str
    description: str
    display_min: float = 0.0  # range of a meter or chart axis
    display_max: float = 1.0
    limit_min: Optional[float] = None  # operating limits: a value past them is an exceedance
    limit_max: Optional[float] = None
    symbol: str = ""  # the teletype heading of the print-out (upper case, at most 10 characters)
    print_unit: str = ""  # the unit as the teletype prints it
    print_format: str = "E12.5"  # FORTRAN edit descriptor of the DUMP print-out (sim_core.printout)

    @property
    def displayed(self) -> bool:
        """A D-A channel of the cockpit (a meter, chart or plot); t_s and mode are not."""
        return self.name not in ("t_s", "mode")


V = Variable
VARIABLES = (
    V("t_s", "s", "simulated time", 0, 3000),
    V("mode", "", "machine mode (IC, OP, HOLD, TRA, DA_TEST, END)", 0, 5),
    V("r_ft", "ft", "radius from the Earth's centre", 2.09e7, 2.14e7),
    V("h_ft", "ft", "altitude above the oblate Earth (seed eq. 13)", 0, 500000, 0.0, None),
    V("lat_deg", "deg", "geocentric latitude", -90, 90),
    V("lon_deg", "deg", "longitude relative to the rotating Earth", -180, 180),
    V("xi_deg", "deg", "inertial longitude", -180, 180),
    V("v_fps", "ft/s", "speed relative to the rotating Earth", 0, 30000),
    V("vi_fps", "ft/s", "inertial speed", 0, 30000),
    V("rdot_fps", "ft/s", "radius rate", -2000, 2000),
    V("gamma_deg", "deg", "flight-path angle of the relative velocity", -10, 10),
    V("sigma_deg", "deg", "heading of the relative velocity, from east toward north", -180, 180),
    V("mach", "", "Mach number", 0, 30),
    V("rho_slug_ft3", "slug/ft^3", "air density", 0, 2.4e-3),
    V("qbar_psf", "lbf/ft^2", "dynamic pressure", 0, 500, None, 400.0),
    V("nz_g", "g", "body-normal aerodynamic load factor", -1, 4, None, 3.0),
    V("aero_g", "g", "total aerodynamic acceleration", 0, 4),
    V("cl", "", "lift coefficient", 0, 1.5),
    V("cd", "", "drag coefficient", 0, 1.5),
    # temperature limits: this model's radiation-equilibrium temperatures (Sutton-Graves at R_n = 1 ft,
    # emissivity 0.8), not a material's: the fixed alpha = 35 deg reference entry peaks at 3,706 R;
    # the limit is 100 R above it, i.e. no entry may run hotter than the uncontrolled one by more
    V("Ts_R", "degR", "stagnation temperature", 0, 4000, None, 3800.0),
    V("T_R", "degR", "nose temperature sensor", 0, 4000, None, 3800.0),
    V("Tsdot_R_s", "degR/s", "stagnation temperature rate", -20, 20),
    V("Tdot_R_s", "degR/s", "sensor temperature rate", -20, 20),
    V("DTdot_R_s", "degR/s", "differential temperature rate between the wing sensors", -5, 5),
    V("qdot_btu_ft2s", "BTU/(ft^2 s)", "stagnation heating rate", 0, 100),
    V("qts_btu_ft2", "BTU/ft^2", "integrated stagnation heat load", 0, 60000),
    V("rtg_nm", "nmi", "range to go", 0, 5000),
    V("crtg_nm", "nmi", "cross range to go", -500, 500),
    V("sigma_t_deg", "deg", "heading to the target, from east toward north", -180, 180),
    V("heading_err_deg", "deg", "heading error sigma_T - sigma", -180, 180),
    V("dr_err_nm", "nmi", "down-range error RTG - RTG_d(V), RTG signed along the track", -500, 500),
    V("cr_err_nm", "nmi", "cross-range error CRTG - CRTG_d(V)", -200, 200),
    V("alpha_deg", "deg", "angle of attack", 0, 70, 15.0, 65.0),
    V("beta_deg", "deg", "sideslip", -10, 10),
    V("bank_deg", "deg", "bank angle mu of the lift vector", -90, 90),
    V("p_dps", "deg/s", "body roll rate", -20, 20),
    V("q_dps", "deg/s", "body pitch rate", -20, 20),
    V("r_dps", "deg/s", "body yaw rate", -20, 20),
    V("theta_deg", "deg", "body pitch angle to the local horizontal", -90, 90),
    V("phi_deg", "deg", "body roll angle", -180, 180),
    V("psi_deg", "deg", "body heading angle", -180, 180),
    V("alpha_dot_dps", "deg/s", "rate of angle of attack", -10, 10),
    V("beta_dot_dps", "deg/s", "rate of sideslip", -10, 10),
    V("delta_e_deg", "deg", "elevator deflection", -40, 25),
    V("delta_a_deg", "deg", "aileron deflection", -20, 20),
    V("delta_r_deg", "deg", "rudder deflection", -20, 20),
    V("jets", "", "reaction jets firing, bit k-1 set when jet k is on", 0, 63),
    V("propellant_slug", "slug", "reaction-control propellant left", 0, 100),
    V("x_ecef_ft", "ft", "Earth-fixed position X (Greenwich meridian, equator)", -2.2e7, 2.2e7),
    V("y_ecef_ft", "ft", "Earth-fixed position Y", -2.2e7, 2.2e7),
    V("z_ecef_ft", "ft", "Earth-fixed position Z (north pole)", -2.2e7, 2.2e7),
)
del V

CH_T_S = 0
CH_MODE = 1
CH_R_FT = 2
CH_H_FT = 3
CH_LAT_DEG = 4
CH_LON_DEG = 5
CH_XI_DEG = 6
CH_V_FPS = 7
CH_VI_FPS = 8
CH_RDOT_FPS = 9
CH_GAMMA_DEG = 10
CH_SIGMA_DEG = 11
CH_MACH = 12
CH_RHO_SLUG_FT3 = 13
CH_QBAR_PSF = 14
CH_NZ_G = 15
CH_AERO_G = 16
CH_CL = 17
CH_CD = 18
CH_TS_R = 19
CH_T_R = 20
CH_TSDOT_R_S = 21
CH_TDOT_R_S = 22
CH_DTDOT_R_S = 23
CH_QDOT_BTU_FT2S = 24
CH_QTS_BTU_FT2 = 25
CH_RTG_NM = 26
CH_CRTG_NM = 27
CH_SIGMA_T_DEG = 28
CH_HEADING_ERR_DEG = 29
CH_DR_ERR_NM = 30
CH_CR_ERR_NM = 31
CH_ALPHA_DEG = 32
CH_BETA_DEG = 33
CH_BANK_DEG = 34
CH_P_DPS = 35
CH_Q_DPS = 36
CH_R_DPS = 37
CH_THETA_DEG = 38
CH_PHI_DEG = 39
CH_PSI_DEG = 40
CH_ALPHA_DOT_DPS = 41
CH_BETA_DOT_DPS = 42
CH_DELTA_E_DEG = 43
CH_DELTA_A_DEG = 44
CH_DELTA_R_DEG = 45
CH_JETS = 46
CH_PROPELLANT_SLUG = 47
CH_X_ECEF_FT = 48
CH_Y_ECEF_FT = 49
CH_Z_ECEF_FT = 50
N_CHANNELS = 51

# The 26 print-out variables of the 1965 program (seed 001, "Mode Control": TYTI, DUMP), in the
# order the teletype types them: (channel, heading, unit as printed, FORTRAN format). Every field
# is 12 characters wide, six to a 72-column line.
_PRINTOUT = (
    ("t_s", "T", "SEC", "F12.2"),
    ("h_ft", "H", "FT", "F12.1"),
    ("v_fps", "V", "FT/SEC", "F12.2"),
    ("gamma_deg", "GAMMA", "DEG", "F12.5"),
    ("sigma_deg", "SIGMA", "DEG", "F12.4"),
    ("lat_deg", "OMEGA", "DEG LAT", "F12.6"),
    ("lon_deg", "LAMBDA", "DEG LON", "F12.6"),
    ("alpha_deg", "ALPHA", "DEG", "F12.4"),
    ("beta_deg", "BETA", "DEG", "F12.4"),
    ("bank_deg", "MU", "DEG", "F12.4"),
    ("p_dps", "P", "DEG/SEC", "F12.5"),
    ("q_dps", "Q", "DEG/SEC", "F12.5"),
    ("r_dps", "R", "DEG/SEC", "F12.5"),
    ("theta_deg", "THETA", "DEG", "F12.4"),
    ("phi_deg", "PHI", "DEG", "F12.4"),
    ("psi_deg", "PSI", "DEG", "F12.4"),
    ("qbar_psf", "QBAR", "LB/FT2", "F12.4"),
    ("nz_g", "N", "G", "F12.6"),
    ("Ts_R", "TS", "DEG R", "F12.3"),
    ("T_R", "T NOSE", "DEG R", "F12.3"),
    ("Tdot_R_s", "TDOT", "DEG R/SEC", "F12.5"),
    ("DTdot_R_s", "DELTA TDOT", "DEG R/SEC", "F12.5"),
    ("rtg_nm", "RTG", "N MI", "F12.3"),
    ("crtg_nm", "CRTG", "N MI", "F12.3"),
    ("dr_err_nm", "DR E", "N MI", "F12.4"),
    ("cr_err_nm", "CR E", "N MI", "F12.4"),
)


def _with_printout(variables):
    spec = {name: (symbol, unit, fmt) for name, symbol, unit, fmt in _PRINTOUT}
    out = []
    for v in variables:
        symbol, unit, fmt = spec.get(v.name, (v.name.upper()[:10], v.unit.upper(), "E12.5"))
        out.append(replace(v, symbol=symbol, print_unit=unit, print_format=fmt))
    return tuple(out)


VARIABLES = _with_printout(VARIABLES)
PRINTOUT = tuple(name for name, *_ in _PRINTOUT)  # the 26 print-out variables, in order
CHANNEL_NAMES = tuple(v.name for v in VARIABLES)
BY_NAME = {v.name: v for v in VARIABLES}
PRINTOUT_CHANNELS = tuple(CHANNEL_NAMES.index(name) for name in PRINTOUT)


def _check_layout():
    constants = {k: v for k, v in globals().items() if k.startswith("CH_")}
    if len(VARIABLES) != N_CHANNELS or len(constants) != N_CHANNELS:
        raise AssertionError("variable dictionary and CH_* constants differ in number")
    for const, index in constants.items():
        if const[3:].lower() != VARIABLES[index].name.lower():
            raise AssertionError(f"{const} = {index} but channel {index} is {VARIABLES[index].name}")
    if len(PRINTOUT) != 26 or len(set(PRINTOUT)) != 26 or not set(PRINTOUT) <= set(BY_NAME):
        raise AssertionError("the print-out must be 26 distinct channels of the dictionary")


_check_layout()
