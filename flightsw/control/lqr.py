"""LQR design of the trajectory tracker (thesis 7.2.1, eqs. 7.15-7.31; 8.4).

Per axis the perturbation dynamics are ``d/dt [dr, dv] = A [dr, dv] + B du`` with
``A = [[0, I], [-mu/r^3 I, 0]]`` (eq. 7.16, r constant), ``B = [0; I]`` (eq. 7.17). Q and R
follow Bryson's rule (eqs. 7.22, 7.23): ``Q = diag(1/dx_max^2)``, ``R = diag(1/du_max^2)``
with ``du_max = (tracker thrust margin / design mass) / sqrt(3)`` per axis (eq. 7.25:
191 N / 1,800 kg = 0.106 m/s^2). K solves the continuous algebraic Riccati equation
(eq. 7.29) and ``K = R^-1 B^T P`` (eq. 7.30).

scipy is used here, at initialisation only (design.md: never in a step). The state is
ordered ``[dr_x, dr_y, dr_z, dv_x, dv_y, dv_z]`` in the landing-site axes L (x south,
y east, z up), so the z row carries the vertical margin of Table 2.3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from flightsw.mission.scenario import Scenario
from flightsw.vehicle.engine import EngineLimits

Array = NDArray[np.float64]


def bryson_q(position_margin_m: tuple[float, ...], velocity_margin_m_s: tuple[float, ...]) -> Array:
    """Eq. 7.22/7.24: ``Q = diag(1/dr_max^2, 1/dv_max^2)`` (6 x 6)."""
    d = [1.0 / v**2 for v in (*position_margin_m, *velocity_margin_m_s)]
    return np.diag(d)


def bryson_r(accel_margin_m_s2: float) -> Array:
    """Eq. 7.23/7.25: ``R = diag(1/(a_max sqrt(1/3))^2)`` (3 x 3): the magnitude margin
    shared evenly over three axes."""
    per_axis = accel_margin_m_s2 * math.sqrt(1.0 / 3.0)
    return np.eye(3) / per_axis**2


def tracker_system(mu_m3_s2: float, radius_m: float) -> tuple[Array, Array]:
    """``A`` (eq. 7.16) and ``B`` (eq. 7.17) for the radius ``radius_m``."""
    A = np.zeros((6, 6))
    A[0:3, 3:6] = np.eye(3)
    A[3:6, 0:3] = -mu_m3_s2 / radius_m**3 * np.eye(3)
    B = np.zeros((6, 3))
    B[3:6, :] = np.eye(3)
    return A, B


def lqr_gain(A: Array, B: Array, Q: Array, R: Array) -> tuple[Array, Array, Array]:
    """``(K, P, eig(A - B K))`` from the Riccati equation (eqs. 7.29, 7.30)."""
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ P)
    eig = np.linalg.eigvals(A - B @ K)
    order = np.lexsort((eig.imag, eig.real))
    return K, P, eig[order]


@dataclass(frozen=True)
class TrackerDesign:
    """Gains of both phases: ``K_ap`` with the margins of eq. 7.24 (AP, and eq. 7.31),
    ``K_mbp`` with the relaxed margins of 8.4; eigenvalues of ``A - B K``."""

    accel_margin_m_s2: float
    radius_m: float
    mu_m3_s2: float
    K_ap: Array
    K_mbp: Array
    eig_ap: Array
    eig_mbp: Array

    @classmethod
    def from_scenario(cls, sc: Scenario) -> TrackerDesign:
        """Design from a scenario: the engine's tracker margin over ``design_mass_kg``
        (7.2.1), and r = the PDI radius or the site radius (``design_radius``)."""
        t = sc.flightsw.tracker
        eng = EngineLimits.from_config(sc.vehicle.engine)
        a_max = eng.tracker_margin_N / t.design_mass_kg
        if t.design_radius == "initial":
            radius = sc.moon.surface_radius_m + sc.pdi.perilune_altitude_m
        else:
            radius = sc.moon.surface_radius_m + sc.landing_site.altitude_m
        return cls.design(
            sc.moon.gm_m3_s2,
            radius,
            a_max,
            ap_margins=(t.ap_position_margin_m, t.ap_velocity_margin_m_s),
            mbp_margins=(t.mbp_position_margin_m, t.mbp_velocity_margin_m_s),
        )

    @classmethod
    def design(
        cls,
        mu_m3_s2: float,
        radius_m: float,
        accel_margin_m_s2: float,
        *,
        ap_margins: tuple[tuple[float, ...], tuple[float, ...]],
        mbp_margins: tuple[tuple[float, ...], tuple[float, ...]],
    ) -> TrackerDesign:
        """Both gains for explicit numbers (see module docstring)."""
        A, B = tracker_system(mu_m3_s2, radius_m)
        R = bryson_r(accel_margin_m_s2)
        K_ap, _, e_ap = lqr_gain(A, B, bryson_q(*ap_margins), R)
        K_mbp, _, e_mbp = lqr_gain(A, B, bryson_q(*mbp_margins), R)
        for K in (K_ap, K_mbp):
            K.setflags(write=False)
        return cls(accel_margin_m_s2, radius_m, mu_m3_s2, K_ap, K_mbp, e_ap, e_mbp)
