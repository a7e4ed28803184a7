"""Range-to-go, cross-range-to-go, heading to target and the guidance errors (eqs. 36-41).

The spherical trigonometry is written in atan2 form so it holds in every quadrant and at zero
range. Cross range is the exact great-circle cross-track distance, sin CR = -sin(sigma_T - sigma)
sin(theta_RTG); the seed's tan CR = -tan(sigma_T - sigma) sin(theta_RTG) is its small-angle
form and blows up at a 90-degree heading error. The sign is the seed's: a target to the left
(north of an eastward track) gives a negative cross range.
"""

import math

from sim_core.angles import wrap_pi
from sim_core.jit import kernel


@kernel
def target_geometry(lat_rad, lon_rad, tgt_lat_rad, tgt_lon_rad, sigma_rad):
    """(sigma_T, theta_RTG, cross-range angle, heading error), all in radians."""
    dlon = tgt_lon_rad - lon_rad
    s, c = math.sin(lat_rad), math.cos(lat_rad)
    st, ct = math.sin(tgt_lat_rad), math.cos(tgt_lat_rad)
    north = c * st - s * ct * math.cos(dlon)
    east = ct * math.sin(dlon)
    sigma_t = math.atan2(north, east)  # eq. 36, measured from east toward north
    cos_theta = s * st + c * ct * math.cos(dlon)
    theta = math.atan2(math.hypot(north, east), cos_theta)  # eq. 37
    heading_err = wrap_pi(sigma_t - sigma_rad)  # eq. 39
    arg = -math.sin(heading_err) * math.sin(theta)
    cr = math.asin(min(1.0, max(-1.0, arg)))  # eq. 38
    return sigma_t, theta, cr, heading_err


@kernel
def along_track_angle(theta_rad, heading_err_rad):
    """The signed along-track angle to the target's foot on the present great circle (spherical
    right triangle: tan AT = tan theta cos psi), negative once the target is behind. The down-range
    error needs the sign: theta itself never goes negative, so past the target an unsigned range to
    go reads as 'short' and the guidance would stretch the overshoot."""
    return math.atan2(math.sin(theta_rad) * math.cos(heading_err_rad), math.cos(theta_rad))


@kernel
def profile_at(v_fps, profile_v_fps, profile_values):
    """A nominal-entry profile stored against relative velocity (RTG_d(V), CRTG_d(V)), linear
    between points and held beyond the ends; an empty profile reads as zero."""
    n = profile_v_fps.shape[0]
    if n == 0:
        return 0.0
    if v_fps <= profile_v_fps[0]:
        return profile_values[0]
    if v_fps >= profile_v_fps[n - 1]:
        return profile_values[n - 1]
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if profile_v_fps[mid] <= v_fps:
            lo = mid
        else:
            hi = mid
    f = (v_fps - profile_v_fps[lo]) / (profile_v_fps[hi] - profile_v_fps[lo])
    return profile_values[lo] + f * (profile_values[hi] - profile_values[lo])
