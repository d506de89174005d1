"""Non-dimensional units for the conic problem (issue 3, solver-notes "Scale it").

Unscaled, positions are ~1e3-1e6 m while a dt ~ 1e-4: ECOS turns inaccurate and QOCO returns
wrong optima flagged optimal. Every backend therefore sees scaled variables

    r = rf + L rs,   v = V vs,   z = ln m0 + Z zs,   tau = ACC taus,   sigma = ACC sigmas,

with L the distance to go [m], V the largest speed [m/s], T = L/V [s], ACC = V/T [m/s^2] and
Z = ln(m0 / (m0 - a T_h tf)) (the largest possible drop of z). The cone constraints keep
their form because r, tau and sigma are scaled isotropically and r is offset by the target
(the glide-slope apex). Dynamics rows are divided by the state scale, so they read
``xs_k+1 = Ahat_k xs_k + Bhat_k us_k + chat_k`` with O(1) and O(dt/T) coefficients.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flightsw.guidance.problem import Array, ProblemData


@dataclass
class Scaling:
    """Units of the scaled problem; ``x = dx * xs + ox``, ``u = du * us`` (SI)."""

    length_m: float
    speed_m_s: float
    z_unit: float
    dx: Array  # (7,) state units
    ox: Array  # (7,) state offsets
    du: Array  # (4,) control units

    @property
    def time_s(self) -> float:
        """T = L/V [s]."""
        return self.length_m / self.speed_m_s

    @property
    def accel_m_s2(self) -> float:
        """ACC = V/T [m/s^2]."""
        return self.speed_m_s / self.time_s

    @classmethod
    def for_problem(cls, data: ProblemData) -> Scaling:
        """Units from the problem's boundary conditions (all strictly positive)."""
        L = max(float(np.linalg.norm(data.r0_m - data.rf_m)), 1.0)
        V = max(
            float(np.linalg.norm(data.v0_m_s)),
            float(np.linalg.norm(data.vf_m_s)),
            float(np.linalg.norm(data.v0_m_s - data.vf_m_s)),
            L / data.tf_s,
            1e-3,
        )
        m_end = data.m0_kg - data.alpha_s_m * data.thrust_max_N * data.tf_s
        Z = math.log(data.m0_kg / m_end) if m_end > 0.0 else 1.0
        Z = max(Z, 1e-6)
        acc = V * V / L
        dx = np.array([L, L, L, V, V, V, Z])
        ox = np.zeros(7)
        ox[0:3] = data.rf_m
        ox[6] = data.z0
        return cls(L, V, Z, dx, ox, np.full(4, acc))

    def update(self, data: ProblemData) -> None:
        """Recompute the units in place for new boundary conditions."""
        new = Scaling.for_problem(data)
        self.length_m, self.speed_m_s, self.z_unit = new.length_m, new.speed_m_s, new.z_unit
        self.dx[:] = new.dx
        self.ox[:] = new.ox
        self.du[:] = new.du
