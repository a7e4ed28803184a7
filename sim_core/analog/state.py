"""Index constants of the analog section (PACE 231R) and of the words it exchanges.

The analog integrates continuously in the original; here it is stepped with a fixed fine step.
"""

# --- integrated analog state ---
Y_P = 0  # body roll rate, rad/s, relative to inertial space
Y_Q = 1
Y_R = 2
Y_Q0 = 3  # attitude quaternion, body -> local north-east-down (scalar first)
Y_Q1 = 4
Y_Q2 = 5
Y_Q3 = 6
Y_GAMMA = 7  # flight-path angle, carried between digital frames from the held rate terms
Y_SIGMA = 8  # heading (east toward north), likewise
Y_DE = 9  # elevator position, rad (rate-limited actuator)
Y_DA = 10
Y_DR = 11
Y_TDOT_F = 12  # sensor temperature rate after the TRFCS input filter, R/s
Y_DTDOT_F = 13  # differential temperature rate after its filter, R/s
Y_PROPELLANT = 14  # reaction-control propellant left, slug
Y_TDOT_S = 15  # the same temperature rate through a slow filter: the phugoid path of the pitch law
Y_MU_CMD = 16  # the bank command after its rate limiter (a fast roll at high alpha couples into pitch)
Y_TDOT_LEAD = 17  # the trajectory's temperature rate through a short filter: the skip path's lead
Y_RANGE_BANK_I = 18  # the range bank's integral part, rad (trfcs.range_bank_integral_rate)
Y_LD_RATIO = 19  # the L/D estimate: measured L/D over the onboard tables' at the flown alpha (trfcs.ld_ratio_rate)
N_Y = 20

# --- trajectory words: digital -> analog every T1, held between ---
W_V_FPS = 0
W_QBAR_PSF = 1
W_MACH = 2
W_GAMMA = 3
W_SIGMA = 4
W_GAMMADOT_GRAV = 5  # non-aerodynamic part of the flight-path rate (gravity, curvature, rotation)
W_SIGMADOT_GRAV = 6
W_WN_N = 7  # rotation rate of the local north-east-down frame, rad/s, in its own axes
W_WN_E = 8
W_WN_D = 9
W_TS_R = 10
W_TSDOT_R_S = 11
W_DR_ERR_FT = 12
W_CR_ERR_FT = 13
W_HEADING_ERR = 14
W_MASS_SLUG = 15
W_LD_MEAS = 16  # the measured L/D: the ratio of the aerodynamic accelerations across and along the velocity
W_RTG_FT = 17  # the range to go, signed along the track (eq. 40's; < 0 past the target)
N_WORDS = 18

# --- function-generator outputs: DOS -> analog every 2 SM8, held between ---
F_CM = 0
F_CL = 1
F_CD = 2
F_CY_BETA = 3
F_CN_BETA = 4
F_CL_BETA = 5
F_CN_DA = 6
F_CL_DA = 7
N_FG = 8

# --- pilot and instructor inputs, applied at frame boundaries ---
I_TDOT_CMD_R_S = 0  # manual mode: the pilot's temperature-rate command
I_BANK_TRIM = 1  # manual mode: bank / cross-range trim, rad
I_GUIDANCE_FAIL = 2  # 0 ok, 1 frozen, 2 wild
I_SENSOR_FAIL = 3  # nose temperature sensor: 0 ok, 1 failed (reads zero rate)
I_JET_STUCK_ON = 4  # jet number 1..6 stuck on, 0 none
I_JET_FAILED_OFF = 5  # jet number failed off, 0 none
I_ELEVATOR_STUCK = 6  # 0 free, 1 stuck where it is
I_CONTROL_MODE = 7  # 0 fixed, 1 auto, 2 manual
I_FIXED_ALPHA = 8  # fixed mode: the held angle of attack, rad
I_FIXED_BANK = 9  # fixed mode: the held bank, rad
I_FROZEN_DR_FT = 10  # guidance failure "frozen": the errors it froze at
I_FROZEN_CR_FT = 11
I_TDOT_SENSOR_BIAS_R_S = 12  # a constant error of the nose sensor's temperature-rate output
N_INPUTS = 13

GUIDANCE_OK = 0
GUIDANCE_FROZEN = 1
GUIDANCE_WILD = 2  # hard-over: the guidance demands its largest bias and bank

CONTROL_FIXED = 0
CONTROL_AUTO = 1
CONTROL_MANUAL = 2
CONTROL_MODES = {"fixed": CONTROL_FIXED, "auto": CONTROL_AUTO, "manual": CONTROL_MANUAL}

# --- analog outputs of a step (for telemetry and the DOS) ---
O_ALPHA = 0
O_BETA = 1
O_MU = 2
O_ALPHA_DOT = 3
O_BETA_DOT = 4
O_MU_DOT = 5
O_THETA = 6
O_PHI = 7
O_PSI = 8
O_TDOT_R_S = 9  # sensor temperature rate (eq. 53)
O_DTDOT_R_S = 10  # eq. 55
O_ALPHA_CMD = 11
O_MU_CMD = 12
O_DE_CMD = 13
O_DA_CMD = 14
O_DR_CMD = 15
O_JETS = 16  # bit mask
O_NZ_G = 17
N_OUT = 18
