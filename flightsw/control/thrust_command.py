"""Commanded specific thrust -> thrust magnitude, throttle and commanded attitude (7.2.1).

The main engine fires along +z_B, so the commanded attitude puts +z_B along the commanded
specific thrust ``u = u0 + du`` (eq. 7.20) and the magnitude is ``T = m |u|``, clamped to
the engine's ``[thrust_min_N, thrust_max_N]``.

Roll convention (thrust-axis roll is free; we hold it deterministically): the body y axis
is the projection of a fixed inertial *roll reference* ``n_I`` onto the plane normal to
z_B, ``y_B = unit(n_I - (n_I . z_B) z_B)``, ``x_B = y_B x z_B``. The default reference is
the descent-plane normal ``unit(r0 x v0)`` of the initial estimate: the thrust stays close
to the descent plane, so ``n_I`` is nearly normal to z_B throughout and the roll angle
about the thrust axis stays constant (zero twist), with no path dependence. When z_B comes
within ``1e-6`` rad of ``n_I`` the previous y_B is projected instead. When ``|u|`` is below
``min_accel_m_s2`` the previous direction is held. The quaternion is kept in the previous
command's hemisphere (``quat_continuous``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from flightsw.attitude.quaternion import dcm_from_quat, quat_continuous, quat_from_dcm
from flightsw.vehicle.engine import EngineLimits

Array = NDArray[np.float64]


class ThrustCommand:
    """Thrust and attitude command generation (module docstring)."""

    def __init__(self, engine: EngineLimits, min_accel_m_s2: float = 1e-6) -> None:
        self.thrust_min_N = engine.thrust_min_N
        self.thrust_max_N = engine.thrust_max_N
        self.min_accel = float(min_accel_m_s2)
        self.roll_ref_I = np.array([0.0, 0.0, 1.0])
        self.z_B_I = np.array([0.0, 0.0, 1.0])
        self.y_B_I = np.array([0.0, 1.0, 0.0])
        self.q_BI_cmd = np.array([0.0, 0.0, 0.0, 1.0])
        self._R = np.zeros((3, 3))
        self._q = np.zeros(4)
        self.thrust_N = 0.0
        self.throttle = 0.0
        self.saturated = False

    def reset(self, roll_ref_I: Array, q_BI_initial: Array) -> None:
        """Set the roll reference (unit vector in I; e.g. ``unit(r0 x v0)``) and the
        hemisphere / axes of the initial attitude."""
        n = math.sqrt(float(np.dot(roll_ref_I, roll_ref_I)))
        if not n > 0.0:
            raise ValueError("roll reference must be non-zero")
        self.roll_ref_I[:] = roll_ref_I
        self.roll_ref_I /= n
        self.q_BI_cmd[:] = q_BI_initial
        dcm_from_quat(self.q_BI_cmd, out=self._R)
        self.y_B_I[:] = self._R[1]
        self.z_B_I[:] = self._R[2]

    def step(self, accel_I_m_s2: Array, mass_kg: float) -> None:
        """Command for specific thrust ``accel_I_m_s2`` (I) [m/s^2] and mass [kg]: writes
        :attr:`thrust_N`, :attr:`throttle`, :attr:`q_BI_cmd`, :attr:`z_B_I`."""
        ax, ay, az = float(accel_I_m_s2[0]), float(accel_I_m_s2[1]), float(accel_I_m_s2[2])
        a = math.sqrt(ax * ax + ay * ay + az * az)
        T = mass_kg * a
        self.saturated = False
        if T > self.thrust_max_N:
            T = self.thrust_max_N
            self.saturated = True
        elif T < self.thrust_min_N:
            T = self.thrust_min_N
            self.saturated = True
        self.thrust_N = T
        self.throttle = T / self.thrust_max_N
        if a > self.min_accel:
            z = self.z_B_I
            z[0], z[1], z[2] = ax / a, ay / a, az / a
        self._attitude()

    def _attitude(self) -> None:
        z = self.z_B_I
        zx, zy, zz = float(z[0]), float(z[1]), float(z[2])
        n = self.roll_ref_I
        dot = float(n[0]) * zx + float(n[1]) * zy + float(n[2]) * zz
        yx, yy, yz = float(n[0]) - dot * zx, float(n[1]) - dot * zy, float(n[2]) - dot * zz
        ny = math.sqrt(yx * yx + yy * yy + yz * yz)
        if ny < 1e-6:
            p = self.y_B_I
            dot = float(p[0]) * zx + float(p[1]) * zy + float(p[2]) * zz
            yx, yy, yz = float(p[0]) - dot * zx, float(p[1]) - dot * zy, float(p[2]) - dot * zz
            ny = math.sqrt(yx * yx + yy * yy + yz * yz)
        yx, yy, yz = yx / ny, yy / ny, yz / ny
        self.y_B_I[0], self.y_B_I[1], self.y_B_I[2] = yx, yy, yz
        R = self._R  # rows: body axes in I (R(q_BI) maps I vectors into B)
        R[0, 0], R[0, 1], R[0, 2] = yy * zz - yz * zy, yz * zx - yx * zz, yx * zy - yy * zx
        R[1, 0], R[1, 1], R[1, 2] = yx, yy, yz
        R[2, 0], R[2, 1], R[2, 2] = zx, zy, zz
        quat_from_dcm(R, out=self._q)
        quat_continuous(self._q, self.q_BI_cmd, out=self.q_BI_cmd)
