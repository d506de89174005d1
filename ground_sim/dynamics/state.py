"""Truth state vector layout and a read-only view of it.

``y = [r_I (3) m, v_I (3) m/s, q_BI (4, Shuster, scalar last), omega_B (3) rad/s,
mass (1) kg, thrust (1) N]``: position and velocity in the lunar inertial frame I, attitude
of the body frame B w.r.t. I, body rate in B, total mass, actual main-engine thrust (a
state only when the engine has a first-order lag; otherwise the held command).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

R_I = slice(0, 3)
V_I = slice(3, 6)
Q_BI = slice(6, 10)
OMEGA_B = slice(10, 13)
MASS = 13
THRUST = 14
STATE_SIZE = 15


@dataclass(frozen=True)
class TruthState:
    """A copy of the truth state at integer ``tick`` (time ``t_s = tick / tick_rate``)."""

    tick: int
    t_s: float
    r_I_m: Array
    v_I_m_s: Array
    q_BI: Array
    omega_B_rad_s: Array
    mass_kg: float
    thrust_N: float

    @classmethod
    def from_vector(cls, tick: int, t_s: float, y: Array) -> TruthState:
        return cls(
            tick=tick,
            t_s=t_s,
            r_I_m=y[R_I].copy(),
            v_I_m_s=y[V_I].copy(),
            q_BI=y[Q_BI].copy(),
            omega_B_rad_s=y[OMEGA_B].copy(),
            mass_kg=float(y[MASS]),
            thrust_N=float(y[THRUST]),
        )
