"""Quaternion feedback attitude controller (thesis 7.1, eqs. 7.1-7.14; Wie et al. 1988).

``u = omega x (J omega) - d J omega - k J q_e`` (eq. 7.5 with ``D = d J``, ``K = k J`` as
the derivation 7.6-7.8 requires), ``q_e = q (x) q_c^-1`` (eq. 7.3/7.4, taken in the
``q_e4 >= 0`` hemisphere so the shorter way round is commanded). Gains from the settling
time (eqs. 7.12-7.14): ``d = 8 / t_set``, ``k = 32 / (zeta^2 t_set^2)``; 7.1.2 uses
``t_set = 0.5 s`` and ``t_set = 4 s`` while the error angle ``2 acos(q_e4)`` exceeds 1 deg.

Saturation: the torque is scaled down uniformly (its direction kept, so the rotation stays
an eigen-axis one) until every component is within the RCS capacity of Table 2.2
(:meth:`flightsw.vehicle.RcsLayout.torque_capacity_Nm`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from flightsw.attitude.quaternion import quat_error
from flightsw.mission.flightsw_config import AttitudeControlConfig

Array = NDArray[np.float64]


def feedback_gains(settling_time_s: float, damping_ratio: float) -> tuple[float, float]:
    """``(d, k)`` of eqs. 7.13 and 7.14 [1/s, 1/s^2]."""
    d = 8.0 / settling_time_s
    k = 32.0 / (damping_ratio**2 * settling_time_s**2)
    return d, k


class QuaternionFeedback:
    """Eq. 7.5 with the gain schedule of 7.1.2 and torque saturation.

    ``torque_capacity_Nm``: per-axis RCS limit in B [N m]. Call :meth:`set_inertia` with
    the principal inertias [kg m^2] whenever the mass properties change.
    """

    def __init__(self, cfg: AttitudeControlConfig, torque_capacity_Nm: Array) -> None:
        self.d_small, self.k_small = feedback_gains(cfg.settling_time_s, cfg.damping_ratio)
        self.d_large, self.k_large = feedback_gains(cfg.settling_time_large_s, cfg.damping_ratio)
        self.switch_rad = math.radians(cfg.switch_angle_deg)
        self.capacity = np.array(torque_capacity_Nm, dtype=float).reshape(3)
        if not (self.capacity > 0.0).all():
            raise ValueError("torque capacity must be positive on every axis")
        self.J = np.ones(3)
        self.q_e = np.zeros(4)
        self.torque_B_Nm = np.zeros(3)
        self.error_angle_rad = 0.0
        self.saturated = False
        self.large_gains = False

    def set_inertia(self, J_diag_kg_m2: Array) -> None:
        """Principal inertias ``[Ixx, Iyy, Izz]`` in B [kg m^2] (eqs. 2.2-2.6)."""
        self.J[:] = J_diag_kg_m2

    def step(self, q_BI: Array, omega_B_rad_s: Array, q_BI_cmd: Array) -> Array:
        """Torque in B [N m] for the estimated attitude / rate and the commanded attitude.
        Writes and returns :attr:`torque_B_Nm`."""
        e = quat_error(q_BI_cmd, q_BI, out=self.q_e)
        if e[3] < 0.0:
            e *= -1.0
        c = min(1.0, float(e[3]))
        self.error_angle_rad = 2.0 * math.acos(c)
        self.large_gains = self.error_angle_rad > self.switch_rad
        d, k = (self.d_large, self.k_large) if self.large_gains else (self.d_small, self.k_small)
        w1, w2, w3 = float(omega_B_rad_s[0]), float(omega_B_rad_s[1]), float(omega_B_rad_s[2])
        J1, J2, J3 = float(self.J[0]), float(self.J[1]), float(self.J[2])
        h1, h2, h3 = J1 * w1, J2 * w2, J3 * w3
        u = self.torque_B_Nm
        u[0] = (w2 * h3 - w3 * h2) - d * h1 - k * J1 * float(e[0])
        u[1] = (w3 * h1 - w1 * h3) - d * h2 - k * J2 * float(e[1])
        u[2] = (w1 * h2 - w2 * h1) - d * h3 - k * J3 * float(e[2])
        scale = 1.0
        for i in range(3):
            m = abs(float(u[i])) / float(self.capacity[i])
            if m > scale:
                scale = m
        self.saturated = scale > 1.0
        if self.saturated:
            u *= 1.0 / scale
        return u
