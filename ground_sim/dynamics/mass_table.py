"""Mass properties vs propellant, tabulated from the flight software's mass model.

The compiled propagation loop needs the centre-of-mass height and the principal inertia at
every step (thesis eqs. 2.1-2.6). Rather than re-implementing eqs. 2.1-2.6, the table is
sampled from :class:`flightsw.vehicle.MassModel` on a uniform propellant grid and evaluated
with four-point Lagrange interpolation (cubic; the functions are smooth rational functions
of the propellant mass, so on a 1 kg grid the interpolation error is ~1e-12 relative,
tested against the model).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from flightsw.vehicle import MassModel

Array = NDArray[np.float64]

#: Columns of the table.
COL_H_CM, COL_IXX, COL_IYY, COL_IZZ = 0, 1, 2, 3


class MassPropertyTable:
    """``h_cm`` [m] and ``I_xx, I_yy, I_zz`` [kg m^2] at propellant ``k * step_kg``."""

    def __init__(self, model: MassModel, step_kg: float = 1.0) -> None:
        cap = model.capacity_kg
        n = max(4, math.ceil(cap / step_kg) + 1)
        self.step_kg = cap / (n - 1)
        self.capacity_kg = cap
        self.values = np.zeros((n, 4))
        for k in range(n):
            p = model.properties(min(k * self.step_kg, cap))
            self.values[k] = (p.h_cm_m, p.I_xx_kg_m2, p.I_yy_kg_m2, p.I_zz_kg_m2)

    def at(self, propellant_kg: float) -> Array:
        """``[h_cm, I_xx, I_yy, I_zz]`` at ``propellant_kg`` (clamped to the tank)."""
        out = np.zeros(4)
        lagrange4(self.values, self.step_kg, propellant_kg, out)
        return out


@numba.njit(cache=True, nogil=True)
def lagrange4(values: Array, step: float, x: float, out: Array) -> None:
    """Four-point Lagrange interpolation of every column of ``values`` at ``x`` (clamped)."""
    n = values.shape[0]
    s = x / step
    if s < 0.0:
        s = 0.0
    if s > n - 1:
        s = float(n - 1)
    i = math.floor(s) - 1  # nodes i .. i+3 around s
    if i < 0:
        i = 0
    if i > n - 4:
        i = n - 4
    u = s - i  # in [0, 3]
    w0 = -(u - 1.0) * (u - 2.0) * (u - 3.0) / 6.0
    w1 = u * (u - 2.0) * (u - 3.0) / 2.0
    w2 = -u * (u - 1.0) * (u - 3.0) / 2.0
    w3 = u * (u - 1.0) * (u - 2.0) / 6.0
    for c in range(values.shape[1]):
        out[c] = (
            w0 * values[i, c]
            + w1 * values[i + 1, c]
            + w2 * values[i + 2, c]
            + w3 * values[i + 3, c]
        )
