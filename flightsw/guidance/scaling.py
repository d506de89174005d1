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

    @staticmethod
    def _units(data: ProblemData) -> tuple[float, float, float]:
        """L [m], V [m/s], Z of the problem's boundary conditions (all strictly positive)."""
        d, v0, vf = data.rf_m - data.r0_m, data.v0_m_s, data.vf_m_s
        L = max(math.sqrt(float(d @ d)), 1.0)
        dv0 = math.sqrt(float(v0 @ v0))
        dvf = math.sqrt(float(vf @ vf))
        ddv = math.sqrt(sum((float(v0[i]) - float(vf[i])) ** 2 for i in range(3)))
        V = max(dv0, dvf, ddv, L / data.tf_s, 1e-3)
        m_end = data.m0_kg - data.alpha_s_m * data.thrust_max_N * data.tf_s
        Z = math.log(data.m0_kg / m_end) if m_end > 0.0 else 1.0
        return L, V, max(Z, 1e-6)

    @classmethod
    def for_problem_shape(cls) -> Scaling:
        """Unit placeholders (all 1) to be set by :meth:`update`; arrays allocated here."""
        return cls(1.0, 1.0, 1.0, np.ones(7), np.zeros(7), np.ones(4))

    @classmethod
    def for_problem(cls, data: ProblemData) -> Scaling:
        """Units from the problem's boundary conditions (all strictly positive)."""
        out = cls(1.0, 1.0, 1.0, np.zeros(7), np.zeros(7), np.zeros(4))
        out.update(data)
        return out

    def update(self, data: ProblemData) -> None:
        """Recompute the units in place for new boundary conditions (no new arrays)."""
        L, V, Z = self._units(data)
        self.length_m, self.speed_m_s, self.z_unit = L, V, Z
        self.dx[0:3] = L
        self.dx[3:6] = V
        self.dx[6] = Z
        self.ox[0:3] = data.rf_m
        self.ox[3:6] = 0.0
        self.ox[6] = data.z0
        self.du[:] = V * V / L
