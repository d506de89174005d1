"""Principal inertias versus propellant mass, tabulated once (thesis eqs. 2.1-2.6).

:class:`~flightsw.vehicle.MassModel` builds a dataclass per call; the flight software
tabulates it at construction and interpolates linearly into a preallocated buffer.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from flightsw.mission.scenario import VehicleConfig
from flightsw.vehicle.mass_model import MassModel

Array = NDArray[np.float64]


class InertiaTable:
    """``J(m_p)`` on ``n`` evenly spaced propellant masses from empty to full."""

    def __init__(self, vehicle: VehicleConfig, n: int = 257) -> None:
        model = MassModel(vehicle)
        self.dry_mass_kg = vehicle.dry_mass_kg
        self.capacity_kg = model.capacity_kg
        self.step_kg = self.capacity_kg / (n - 1)
        self.J = np.zeros((n, 3))
        for i in range(n):
            p = model.properties(min(i * self.step_kg, self.capacity_kg))
            self.J[i] = (p.I_xx_kg_m2, p.I_yy_kg_m2, p.I_zz_kg_m2)
        self.n = n
        self.out = np.zeros(3)

    def lookup(self, mass_kg: float) -> Array:
        """Inertias [kg m^2] at total mass ``mass_kg`` (clamped to the tank); returns
        :attr:`out`."""
        mp = mass_kg - self.dry_mass_kg
        x = mp / self.step_kg
        if not x > 0.0:
            x = 0.0
        if x > self.n - 1:
            x = float(self.n - 1)
        i = min(int(x), self.n - 2)
        w = x - i
        for j in range(3):
            self.out[j] = (1.0 - w) * float(self.J[i, j]) + w * float(self.J[i + 1, j])
        return self.out
