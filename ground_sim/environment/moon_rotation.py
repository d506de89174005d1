"""Moon orientation: the inertial frame I at the scenario epoch and the co-rotating frame C.

Thesis 3.2/3.4: I is Moon-centred with z_I along the spin axis and x_I through the prime
meridian at PDI; C rotates about z_I with the sidereal rate omega_C (period 27.321661 days,
ch. 6) and coincides with I at t = 0, so ``r_C = R(q_CI(t)) r_I`` with
``q_CI = q(k, omega_C t)`` (see :mod:`flightsw.attitude.frames` for the sign note).

Orientation of I in the ICRF at the epoch: the IAU WGCCRE 2009 model of the Moon
(Archinal et al. 2011, Celest. Mech. Dyn. Astr. 109:101, Table 2: pole right ascension
alpha_0, declination delta_0 and prime-meridian angle W with the E1..E13 nutation/libration
terms), i.e. the Mean-Earth/polar-axis frame. During the flight the body-fixed frame of the
gravity model is C (uniform rotation about the epoch's pole, the thesis baseline). The
GRGM1200A coefficients are given in the DE430 principal-axis frame, which differs from the
mean-Earth frame by a constant rotation of about 0.02 deg (~0.6 km on the surface); this
offset is not applied (docs/truth_model.md, known limitations).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

_D2R = math.pi / 180.0


def moon_iau_angles_deg(d_tdb_days: float) -> tuple[float, float, float]:
    """``(alpha_0, delta_0, W)`` [deg] of the Moon (IAU 2009) at ``d`` TDB days from J2000."""
    d = d_tdb_days
    T = d / 36525.0
    E = [
        0.0,
        125.045 - 0.0529921 * d,
        250.089 - 0.1059842 * d,
        260.008 + 13.0120009 * d,
        176.625 + 13.3407154 * d,
        357.529 + 0.9856003 * d,
        311.589 + 26.4057084 * d,
        134.963 + 13.0649930 * d,
        276.617 + 0.3287146 * d,
        34.226 + 1.7484877 * d,
        15.134 - 0.1589763 * d,
        119.743 + 0.0036096 * d,
        239.961 + 0.1643573 * d,
        25.053 + 12.9590088 * d,
    ]
    s = [math.sin(e * _D2R) for e in E]
    c = [math.cos(e * _D2R) for e in E]
    alpha = (
        269.9949
        + 0.0031 * T
        - 3.8787 * s[1]
        - 0.1204 * s[2]
        + 0.0700 * s[3]
        - 0.0172 * s[4]
        + 0.0072 * s[6]
        - 0.0052 * s[10]
        + 0.0043 * s[13]
    )
    delta = (
        66.5392
        + 0.0130 * T
        + 1.5419 * c[1]
        + 0.0239 * c[2]
        - 0.0278 * c[3]
        + 0.0068 * c[4]
        - 0.0029 * c[6]
        + 0.0009 * c[7]
        + 0.0008 * c[10]
        - 0.0009 * c[13]
    )
    W = (
        38.3213
        + 13.17635815 * d
        - 1.4e-12 * d * d
        + 3.5610 * s[1]
        + 0.1208 * s[2]
        - 0.0642 * s[3]
        + 0.0158 * s[4]
        + 0.0252 * s[5]
        - 0.0066 * s[6]
        - 0.0047 * s[7]
        - 0.0046 * s[8]
        + 0.0028 * s[9]
        + 0.0052 * s[10]
        + 0.0040 * s[11]
        + 0.0019 * s[12]
        - 0.0044 * s[13]
    )
    return alpha, delta, W


def _rot_x(a: float) -> Array:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def _rot_z(a: float) -> Array:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def R_I_from_icrf(d_tdb_days: float) -> Array:
    """DCM mapping ICRF vectors into I at the epoch (``v_I = R v_ICRF``).

    ``R = R3(W) R1(90 deg - delta_0) R3(90 deg + alpha_0)`` (frame rotations), so z_I is
    the IAU pole and x_I the prime meridian at the epoch.
    """
    alpha, delta, W = moon_iau_angles_deg(d_tdb_days)
    return _rot_z(W * _D2R) @ _rot_x((90.0 - delta) * _D2R) @ _rot_z((90.0 + alpha) * _D2R)


def R_CI(t_s: float, omega_rad_s: float) -> Array:
    """``R(q_CI(t))`` (eq. 3.11, sign per flightsw.attitude.frames): I -> C at ``t_s``."""
    return _rot_z(omega_rad_s * t_s)
