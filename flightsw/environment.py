"""On-board environment model: the point-mass gravity of the Moon (thesis eq. 3.25, as used
in the EKF dynamics of eq. 8.2).

``g_I(r_I) = -mu r_I / |r_I|^3`` [m/s^2] for a position ``r_I`` [m] in the inertial frame I
(any frame centred on the Moon's centre of mass works: the model is isotropic). One
implementation for the flight software; the EKF propagation (eq. 8.15) and the GNC loop's
hover acceleration use it. With ``out=`` nothing is allocated (flight step); without it a
new array is returned (build time, tests).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def point_mass_gravity_factor(x_m: float, y_m: float, z_m: float, mu_m3_s2: float) -> float:
    """``-mu / |r|^3`` [1/s^2] of the point-mass gravity ``g = factor * r`` (eq. 3.25)."""
    r2 = x_m * x_m + y_m * y_m + z_m * z_m
    return -mu_m3_s2 / (r2 * math.sqrt(r2))


def point_mass_gravity(r_m: Array, mu_m3_s2: float, out: Array | None = None) -> Array:
    """Point-mass gravitational acceleration ``-mu r / |r|^3`` [m/s^2] at ``r_m`` [m]
    (eq. 3.25, in eq. 8.2), in the frame of ``r_m``. Written into ``out`` (3,) when given (no
    allocation), else into a new array."""
    x, y, z = float(r_m[0]), float(r_m[1]), float(r_m[2])
    c = point_mass_gravity_factor(x, y, z, mu_m3_s2)
    if out is None:
        out = np.empty(3)
    out[0] = c * x
    out[1] = c * y
    out[2] = c * z
    return out


def point_mass_gravity_magnitude(radius_m: float, mu_m3_s2: float) -> float:
    """``|g| = mu / r^2`` [m/s^2] at distance ``radius_m`` [m] from the centre (eq. 3.25)."""
    return mu_m3_s2 / (radius_m * radius_m)
