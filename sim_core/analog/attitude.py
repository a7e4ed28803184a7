"""Attitude kinematics of the analog section: the body attitude relative to the local
north-east-down frame, the Euler angles (eqs. 48-49) and the aerodynamic angles.

The attitude is carried as a quaternion rather than as the seed's three integrated Euler angles:
eqs. 48-49 are singular at theta = +/-90 deg, which a tumbling body (NESC case 02) passes
through. theta, phi, psi are read off the quaternion, so they are the same angles. alpha,
beta and mu are computed from the attitude and the direction of the relative velocity, and
their rates from the same kinematics, so attitude and aerodynamic angles can never drift apart
(the seed integrated alpha-dot and beta-dot, eqs. 50-51, which are these rates in closed form).
"""

import math

from sim_core.jit import inline_kernel, kernel
from sim_core.vecmath import vasin, vatan2


@inline_kernel
def dcm_elements(q0, q1, q2, q3):
    """The body -> NED direction cosines (v_ned = c @ v_body) as (c00, c01, c02, c10, ..., c22)."""
    return (q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3, 2.0 * (q1 * q2 - q0 * q3), 2.0 * (q1 * q3 + q0 * q2),
            2.0 * (q1 * q2 + q0 * q3), q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3, 2.0 * (q2 * q3 - q0 * q1),
            2.0 * (q1 * q3 - q0 * q2), 2.0 * (q2 * q3 + q0 * q1), q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3)


@kernel
def dcm_from_quaternion(q0, q1, q2, q3, c):
    """c[i, j]: body -> NED direction cosines (v_ned = c @ v_body)."""
    e = dcm_elements(q0, q1, q2, q3)
    for i in range(3):
        for j in range(3):
            c[i, j] = e[3 * i + j]


@kernel
def quaternion_from_dcm(c, q):
    """Shepperd's method: well conditioned for every attitude."""
    tr = c[0, 0] + c[1, 1] + c[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q[0] = 0.25 * s
        q[1] = (c[2, 1] - c[1, 2]) / s
        q[2] = (c[0, 2] - c[2, 0]) / s
        q[3] = (c[1, 0] - c[0, 1]) / s
    elif c[0, 0] > c[1, 1] and c[0, 0] > c[2, 2]:
        s = 2.0 * math.sqrt(1.0 + c[0, 0] - c[1, 1] - c[2, 2])
        q[0] = (c[2, 1] - c[1, 2]) / s
        q[1] = 0.25 * s
        q[2] = (c[0, 1] + c[1, 0]) / s
        q[3] = (c[0, 2] + c[2, 0]) / s
    elif c[1, 1] > c[2, 2]:
        s = 2.0 * math.sqrt(1.0 + c[1, 1] - c[0, 0] - c[2, 2])
        q[0] = (c[0, 2] - c[2, 0]) / s
        q[1] = (c[0, 1] + c[1, 0]) / s
        q[2] = 0.25 * s
        q[3] = (c[1, 2] + c[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + c[2, 2] - c[0, 0] - c[1, 1])
        q[0] = (c[1, 0] - c[0, 1]) / s
        q[1] = (c[0, 2] + c[2, 0]) / s
        q[2] = (c[1, 2] + c[2, 1]) / s
        q[3] = 0.25 * s
    if q[0] < 0.0:
        for i in range(4):
            q[i] = -q[i]


@kernel
def euler_from_dcm(c):
    """(theta, phi, psi): pitch, roll, heading of the body to the local horizontal (3-2-1)."""
    s = -c[2, 0]
    s = min(1.0, max(-1.0, s))
    return math.asin(s), math.atan2(c[2, 1], c[2, 2]), math.atan2(c[1, 0], c[0, 0])


@kernel
def dcm_from_euler(theta, phi, psi, c):
    ct, st = math.cos(theta), math.sin(theta)
    cf, sf = math.cos(phi), math.sin(phi)
    cp, sp = math.cos(psi), math.sin(psi)
    c[0, 0] = ct * cp
    c[0, 1] = sf * st * cp - cf * sp
    c[0, 2] = cf * st * cp + sf * sp
    c[1, 0] = ct * sp
    c[1, 1] = sf * st * sp + cf * cp
    c[1, 2] = cf * st * sp - sf * cp
    c[2, 0] = -st
    c[2, 1] = sf * ct
    c[2, 2] = cf * ct


@kernel
def velocity_direction_ned(gamma, sigma):
    """Unit relative velocity in NED from flight-path angle and heading (east toward north)."""
    cg = math.cos(gamma)
    return cg * math.sin(sigma), cg * math.cos(sigma), -math.sin(gamma)


@inline_kernel
def _unbanked_axes(vn, ve, vd):
    """The wind frame's y and z axes at zero bank: y horizontal to the right, z below."""
    yn, ye = -ve, vn
    norm = math.sqrt(yn * yn + ye * ye)
    if norm < 1e-12:  # vertical flight: bank is undefined; take north as the reference
        yn, ye, norm = 0.0, 1.0, 1.0
    yn /= norm
    ye /= norm
    # z0 = v x y0
    zn = ve * 0.0 - vd * ye
    ze = vd * yn - vn * 0.0
    zd = vn * ye - ve * yn
    return yn, ye, 0.0, zn, ze, zd


@kernel
def dcm_from_aero_angles(alpha, beta, mu, gamma, sigma, c):
    """Body -> NED from the aerodynamic angles and the velocity direction: C_nb = C_nw C_wb."""
    vn, ve, vd = velocity_direction_ned(gamma, sigma)
    yn, ye, yd, zn, ze, zd = _unbanked_axes(vn, ve, vd)
    cm, sm = math.cos(mu), math.sin(mu)
    # banked wind axes in NED
    wyn, wye, wyd = cm * yn + sm * zn, cm * ye + sm * ze, cm * yd + sm * zd
    wzn, wze, wzd = -sm * yn + cm * zn, -sm * ye + cm * ze, -sm * yd + cm * zd
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    # body axis k in wind components is row k of C_bw
    rows = ((ca * cb, -ca * sb, -sa), (sb, cb, 0.0), (sa * cb, -sa * sb, ca))
    for k in range(3):
        a, b, g = rows[k][0], rows[k][1], rows[k][2]
        c[0, k] = a * vn + b * wyn + g * wzn
        c[1, k] = a * ve + b * wye + g * wze
        c[2, k] = a * vd + b * wyd + g * wzd


@kernel
def aero_angles(c, vn, ve, vd):
    """(alpha, beta, mu) of the body whose attitude is c, flying along the unit vector v (NED),
    and the body components (u, v, w) of that unit vector."""
    alpha, beta, mu, u, v, w, ca, sa, cb, sb, cm, sm = aero_angles_trig(c, vn, ve, vd)
    return alpha, beta, mu, u, v, w


@kernel
def aero_angles_trig(c, vn, ve, vd):
    """aero_angles and the cosines and sines of alpha, beta and mu it computes on the way:
    (alpha, beta, mu, u, v, w, cos alpha, sin alpha, cos beta, sin beta, cos mu, sin mu).

    The cosines and sines are read off the vectors the angles come from (the analog loop needs
    them at every step, and a square root costs less than the four calls it replaces): with the
    unit velocity (u, v, w) in body axes, cos beta = sqrt(u^2 + w^2), cos alpha = u / cos beta,
    sin alpha = w / cos beta, sin beta = v."""
    return aero_angles_trig_of(c[0, 0], c[0, 1], c[0, 2], c[1, 0], c[1, 1], c[1, 2], c[2, 0], c[2, 1], c[2, 2],
                               vn, ve, vd)


@inline_kernel
def aero_angles_trig_of(c00, c01, c02, c10, c11, c12, c20, c21, c22, vn, ve, vd):
    """aero_angles_trig of the attitude given by its nine direction cosines (c_ij = c[i, j])."""
    u = c00 * vn + c10 * ve + c20 * vd
    v = c01 * vn + c11 * ve + c21 * vd
    w = c02 * vn + c12 * ve + c22 * vd
    # vatan2 and vasin (within 2 ulp of libm's): this runs in the analog step, which must
    # compile to SIMD code in the many-run fan (sim_core.hybrid_fan) and be the same arithmetic alone
    alpha = vatan2(w, u)
    sb = min(1.0, max(-1.0, v))
    beta = vasin(sb)
    uw = math.sqrt(u * u + w * w)
    if uw > 1e-300:
        ca, sa = u / uw, w / uw
    else:  # velocity along the body's y axis: alpha is atan2(0, 0) = 0
        ca, sa = 1.0, 0.0
    cb = uw
    # wind y axis in body is (-ca sb, cb, -sa sb); in NED:
    wyn = -ca * sb * c00 + cb * c01 - sa * sb * c02
    wye = -ca * sb * c10 + cb * c11 - sa * sb * c12
    wyd = -ca * sb * c20 + cb * c21 - sa * sb * c22
    yn, ye, yd, zn, ze, zd = _unbanked_axes(vn, ve, vd)
    mu_y = wyn * zn + wye * ze + wyd * zd
    mu_x = wyn * yn + wye * ye + wyd * yd
    mu = vatan2(mu_y, mu_x)
    mu_norm = math.sqrt(mu_x * mu_x + mu_y * mu_y)
    if mu_norm > 1e-300:
        cm, sm = mu_x / mu_norm, mu_y / mu_norm
    else:
        cm, sm = 1.0, 0.0
    return alpha, beta, mu, u, v, w, ca, sa, cb, sb, cm, sm
