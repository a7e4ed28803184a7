"""Index constants of the analog section's parameter vector: vehicle scalars, the TRFCS gains
(assets/trfcs.toml) and the reaction-jet logic settings."""

AP_IXX = 0
AP_IYY = 1
AP_IZZ = 2
AP_S_FT2 = 3
AP_B_FT = 4
AP_C_FT = 5
AP_MASS_SLUG = 6
AP_CL_DR = 7
AP_CN_DR = 8
AP_DE_MIN = 9  # rad
AP_DE_MAX = 10
AP_DA_MAX = 11
AP_DR_MAX = 12
AP_DE_RATE = 13  # rad/s
AP_DA_RATE = 14
AP_DR_RATE = 15
AP_ACTUATOR_TAU_S = 16
# TRFCS pitch channel: alpha_cmd = alpha_ref(V) + K_sp (Tdot_f - Tdot_s) + K_ph (Tdot_s - Tdot_c), limited
AP_K_ALPHA_TDOT = 17  # rad per (R/s) on the band-passed rate: short-period damping
AP_TAU_TDOT_S = 18  # sensor-signal filter
AP_K_DR = 19  # guidance: (R/s) of temperature-rate command per ft of down-range error
AP_TDOT_BIAS_MAX = 20  # R/s: the most guidance may move the temperature-rate command
AP_NZ_LIMIT_G = 21
AP_K_NZ = 22  # rad of alpha per g over the limit
AP_LD_REF = 23  # L/D of the reference equilibrium glide (Tdot_ref)
AP_VC_FPS = 24  # circular speed of the reference equilibrium glide
# lateral: delta_a = K1 (mu - mu_c) + K2 P + K3 delta_r; delta_r = f2(DTdot) + K4 delta_a
AP_K1 = 25
AP_K2 = 26
AP_K3 = 27
AP_K4 = 28
AP_K_DTDOT = 29  # f2 slope, rad of rudder per (R/s)
AP_TAU_DTDOT_S = 30
AP_K_CR = 31  # guidance: rad of bank per ft of cross-range error
AP_MU_MAX = 32  # bank authority, rad
AP_K_MU_TDOT = 33  # f3: bank authority withdrawn per (R/s) of heating above the command
AP_MU_MIN_LIMIT = 34  # f3 never withdraws below this
# reaction jets
AP_JET_QBAR_MAX_PSF = 35  # the jets work below this dynamic pressure
AP_JET_DEADZONE = 36  # rad of attitude error
AP_JET_FULL = 37  # rad of error for 100 % duty
AP_JET_RATE_TAU_S = 38  # rate term of the jet error signal
AP_PWM_TICKS = 39  # pulse-width-modulation period
AP_JET_MIN_PULSE_TICKS = 40
AP_G0_FPS2 = 41
AP_K_ALPHA_Q = 42  # rad of alpha command per rad/s of pitch rate: the pitch damper beside Tdot
AP_K_ALPHA_TDOT_SLOW = 43  # rad per (R/s) on the slowly filtered rate: phugoid (skip) damping
AP_TAU_TDOT_SLOW_S = 44
AP_QBAR_LIMIT_PSF = 45  # dynamic-pressure limiter: alpha raised above this
AP_K_QBAR = 46  # rad of alpha per psf over the limit
AP_TS_GUIDANCE_LIMIT_R = 47  # above this stagnation temperature no bias may ask for faster heating
AP_MU_RATE_MAX = 48  # rad/s: the bank command's rate limit
AP_MU_CMD_TAU_S = 49  # its first-order lag
AP_JET_PITCH_QBAR_MAX_PSF = 50  # the pitch jets work below this dynamic pressure
AP_TAU_TDOT_LEAD_S = 51  # the skip-path lead's short filter
AP_K_MU_SKIP = 52  # f3's skip bank: rad of bank per (R/s) of heating below the reference (schedule skip_bank_scale)
AP_K_ALPHA_HDOT = 53  # rad of alpha per ft/s of climb taken off (schedule hdot_gain_scale): the pull-out's rate term
# 54-58: kept free for the skip work of branch s6-skip (its indices), so the two merge without renumbering
AP_TS_GUIDANCE_FADE_R = 59  # the guidance's alpha-lowering bias fades to nothing over this many R below the Ts limit
AP_QBAR_GUIDANCE_FADE_PSF = 60  # ... and over this many psf below the qbar limiter's onset; 0: no qbar fade
N_AP = 61
