"""The environment + vehicle model the integrator steps: gravity, rotation, third bodies.

:class:`EnvironmentModel` owns the arrays the compiled equations of motion
(:mod:`ground_sim.dynamics.equations`) read; it is built once per flight.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ground_sim.environment.spherical_harmonics import SphericalHarmonicGravity
from ground_sim.environment.third_body import ThirdBodyTable

Array = NDArray[np.float64]


class EnvironmentModel:
    """Gravity field (body-fixed frame C), Moon spin rate and third-body table.

    ``omega_moon_rad_s = 0`` freezes the Moon (C = I). ``third_bodies = None`` disables
    eq. 3.30. ``gravity_ap`` (optional) is the field used from the approach gate on (ch. 6:
    degree 100 in the MBP, 140 in the AP).
    """

    def __init__(
        self,
        gravity: SphericalHarmonicGravity,
        omega_moon_rad_s: float,
        third_bodies: ThirdBodyTable | None = None,
        gravity_ap: SphericalHarmonicGravity | None = None,
    ) -> None:
        self.gravity = gravity
        self.gravity_ap = gravity if gravity_ap is None else gravity_ap
        self.omega_moon_rad_s = float(omega_moon_rad_s)
        self.third_bodies = third_bodies
        if third_bodies is None or not third_bodies.bodies:
            self.tb_gm = np.zeros(0)
            self.tb_step_s = 1.0
            self.tb_pos = np.zeros((0, 2, 3))
            self.tb_vel = np.zeros((0, 2, 3))
        else:
            self.tb_gm = np.ascontiguousarray(third_bodies.gm_m3_s2)
            self.tb_step_s = float(third_bodies.step_s)
            self.tb_pos = np.ascontiguousarray(third_bodies.pos_I_m)
            self.tb_vel = np.ascontiguousarray(third_bodies.vel_I_m_s)

    @property
    def ephemeris_span_s(self) -> float:
        """Last time [s] the third-body table covers (inf without third bodies)."""
        return np.inf if self.third_bodies is None else self.third_bodies.span_s

    def kernel_args(self, approach_phase: bool = False) -> tuple:
        """Arguments of the compiled kernels after ``held`` (degree ... tb_vel), with the
        approach-phase field when ``approach_phase``."""
        g = self.gravity_ap if approach_phase else self.gravity
        return (
            g.degree,
            g.gm_m3_s2,
            g.radius_m,
            g.A,
            g.B,
            g.F,
            g.C,
            g.S,
            g.G0,
            g.work,
            self.tb_gm,
            self.tb_step_s,
            self.tb_pos,
            self.tb_vel,
        )
