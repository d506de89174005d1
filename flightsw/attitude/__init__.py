"""Frames and attitude (thesis 3.2-3.4, 3.6), shared by flightsw and ground_sim.

Quaternions follow Shuster (1993) as the thesis does: vector part first, scalar last,
``q = [q1, q2, q3, q4]``; ``R(q)`` (eq. 3.7) maps vectors of the reference frame into the
rotated frame, so ``v_B = R(q_BI) v_I``; ``q_C = q_B (x) q_A`` (eq. 3.10) is rotation A
followed by B. See docs/conventions.md.
"""

from flightsw.attitude.euler import dcm_312, euler_312_from_dcm, quat_from_euler_312
from flightsw.attitude.frames import (
    MOON_SIDEREAL_RATE_RAD_S,
    SiteFrame,
    cartesian_from_spherical,
    dcm_LC,
    quat_BV_from_ypr,
    quat_CI,
    quat_LC,
    quat_VC,
    r_site_C,
    spherical_from_cartesian,
)
from flightsw.attitude.quaternion import (
    dcm_from_quat,
    quat_conjugate,
    quat_continuous,
    quat_error,
    quat_from_axis_angle,
    quat_from_dcm,
    quat_kinematics,
    quat_multiply,
    quat_normalize,
    quat_rotate,
    skew,
)

__all__ = [
    "MOON_SIDEREAL_RATE_RAD_S",
    "SiteFrame",
    "cartesian_from_spherical",
    "dcm_312",
    "dcm_LC",
    "dcm_from_quat",
    "euler_312_from_dcm",
    "quat_BV_from_ypr",
    "quat_CI",
    "quat_LC",
    "quat_VC",
    "quat_conjugate",
    "quat_continuous",
    "quat_error",
    "quat_from_axis_angle",
    "quat_from_dcm",
    "quat_from_euler_312",
    "quat_kinematics",
    "quat_multiply",
    "quat_normalize",
    "quat_rotate",
    "r_site_C",
    "skew",
    "spherical_from_cartesian",
]
