"""What the digital section reports at the end of a major cycle: trajectory, heating and
guidance channels of a telemetry row (the "trajectory words" sent to the analog every T1)."""

import math

from sim_core import variables as C
from sim_core.digital import state as S
from sim_core.digital.earth import ecef_ft
from sim_core.digital.guidance import along_track_angle, profile_at, target_geometry
from sim_core.angles import wrap_pi
from sim_core.jit import kernel
from sim_core.units import DEG_PER_RAD, FT_PER_NM

# below this horizontal speed a body has no track for the down-range error to be signed along
TRACK_MIN_FPS = 1.0


@kernel
def signed_range_to_go_ft(theta_rad, heading_err_rad, v_fps, gamma_rad, re_ft):
    """The range to go signed along the track (negative once the target is behind), ft. Without a
    track (a body falling straight down: the NESC spheres) the heading is rounding noise and so
    would be the sign: the range stays unsigned there."""
    if v_fps * math.cos(gamma_rad) >= TRACK_MIN_FPS:
        return along_track_angle(theta_rad, heading_err_rad) * re_ft
    return theta_rad * re_ft


@kernel
def fill_digital_channels(row, x, u, p, t_s, aux, profile_v_fps, profile_rtg_ft, profile_crtg_ft):
    """``aux`` must come from a derivative evaluation at ``x`` itself."""
    r = x[S.X_R_FT]
    lat = x[S.X_LAT_RAD]
    xi = x[S.X_XI_RAD]
    lon = wrap_pi(xi - p[S.P_OMEGA_RAD_S] * t_s)
    sigma = aux[S.A_SIGMA_RAD]
    v = aux[S.A_V_FPS]
    re = p[S.P_RE_FT]

    sigma_t, theta, cr, heading_err = target_geometry(lat, lon, p[S.P_TGT_LAT_RAD], p[S.P_TGT_LON_RAD], sigma)
    rtg_ft = theta * re
    crtg_ft = cr * re
    # eq. 40, with the range to go signed along the track (the profile's is the nominal's, which
    # never passes the target, so the two agree until a vehicle overshoots)
    dr_err_ft = signed_range_to_go_ft(theta, heading_err, v, aux[S.A_GAMMA_RAD], re) - profile_at(v, profile_v_fps,
                                                                                                   profile_rtg_ft)
    cr_err_ft = crtg_ft - profile_at(v, profile_v_fps, profile_crtg_ft)  # eq. 41
    x_e, y_e, z_e = ecef_ft(r, lat, lon)

    row[C.CH_T_S] = t_s
    row[C.CH_R_FT] = r
    row[C.CH_H_FT] = aux[S.A_H_FT]
    row[C.CH_LAT_DEG] = lat * DEG_PER_RAD
    row[C.CH_LON_DEG] = lon * DEG_PER_RAD
    row[C.CH_XI_DEG] = wrap_pi(xi) * DEG_PER_RAD
    row[C.CH_V_FPS] = v
    row[C.CH_VI_FPS] = aux[S.A_VI_FPS]
    row[C.CH_RDOT_FPS] = x[S.X_RDOT_FPS]
    row[C.CH_GAMMA_DEG] = aux[S.A_GAMMA_RAD] * DEG_PER_RAD
    row[C.CH_SIGMA_DEG] = sigma * DEG_PER_RAD
    row[C.CH_MACH] = aux[S.A_MACH]
    row[C.CH_RHO_SLUG_FT3] = aux[S.A_RHO_SLUG_FT3]
    row[C.CH_QBAR_PSF] = aux[S.A_QBAR_PSF]
    row[C.CH_NZ_G] = aux[S.A_NZ_G]
    row[C.CH_AERO_G] = aux[S.A_AERO_G]
    row[C.CH_CL] = aux[S.A_CL]
    row[C.CH_CD] = aux[S.A_CD]
    row[C.CH_TS_R] = aux[S.A_TS_R]
    row[C.CH_T_R] = aux[S.A_T_R]
    row[C.CH_TSDOT_R_S] = aux[S.A_TSDOT_R_S]
    row[C.CH_QDOT_BTU_FT2S] = aux[S.A_QDOT_CS] + aux[S.A_QDOT_RS]
    row[C.CH_QTS_BTU_FT2] = x[S.X_QTS_BTU_FT2]
    row[C.CH_RTG_NM] = rtg_ft / FT_PER_NM
    row[C.CH_CRTG_NM] = crtg_ft / FT_PER_NM
    row[C.CH_SIGMA_T_DEG] = sigma_t * DEG_PER_RAD
    row[C.CH_HEADING_ERR_DEG] = heading_err * DEG_PER_RAD
    row[C.CH_DR_ERR_NM] = dr_err_ft / FT_PER_NM
    row[C.CH_CR_ERR_NM] = cr_err_ft / FT_PER_NM
    row[C.CH_ALPHA_DEG] = u[S.U_ALPHA_RAD] * DEG_PER_RAD
    row[C.CH_BETA_DEG] = u[S.U_BETA_RAD] * DEG_PER_RAD
    row[C.CH_BANK_DEG] = u[S.U_MU_RAD] * DEG_PER_RAD
    row[C.CH_X_ECEF_FT] = x_e
    row[C.CH_Y_ECEF_FT] = y_e
    row[C.CH_Z_ECEF_FT] = z_e
