"""Mass properties of the lander as a function of propellant mass (thesis 2.4, eqs. 2.1-2.6).

The structure is a thick-walled hollow cylinder (outer radius r_s, inner radius r_t, height
h_s) of homogeneous density; the propellant is one column of radius r_t resting on the
bottom plane (the lander is under thrust throughout). Heights are measured from the
bottom plane of the G frame along z_G; inertias are about the centre of mass in B.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flightsw.mission.scenario import VehicleConfig


@dataclass(frozen=True)
class MassProperties:
    """Mass [kg], centre-of-mass height above the bottom plane [m], principal inertias
    about the centre of mass in B [kg m^2] and propellant height [m]."""

    mass_kg: float
    propellant_kg: float
    h_cm_m: float
    I_xx_kg_m2: float
    I_yy_kg_m2: float
    I_zz_kg_m2: float
    propellant_height_m: float


class MassModel:
    """Eqs. 2.1-2.6 for one vehicle; evaluate with :meth:`properties`."""

    def __init__(self, vehicle: VehicleConfig) -> None:
        self.m_s = vehicle.dry_mass_kg
        self.h_s = vehicle.height_m
        self.r_s = 0.5 * vehicle.diameter_m
        self.r_t = vehicle.tank_radius_m
        self.rho_p = vehicle.propellant_density_kg_m3
        self.capacity_kg = vehicle.propellant_capacity_kg
        # eq. 2.1: structural density of the hollow cylinder
        self.rho_s = self.m_s / (self.h_s * math.pi * (self.r_s**2 - self.r_t**2))
        # eq. 2.3: structure about its own centre (mid-height)
        ring4 = self.r_s**4 - self.r_t**4
        ring2 = self.r_s**2 - self.r_t**2
        self.I_s_xx = 0.25 * self.rho_s * math.pi * self.h_s * (ring4 + self.h_s**2 * ring2 / 3.0)
        self.I_s_zz = 0.5 * self.rho_s * math.pi * self.h_s * ring4

    def properties(self, propellant_kg: float) -> MassProperties:
        """Mass properties with ``propellant_kg`` on board, 0 <= m_p <= capacity."""
        if not 0.0 <= propellant_kg <= self.capacity_kg * (1.0 + 1e-12):
            raise ValueError(
                f"propellant_kg must be in [0, {self.capacity_kg:.6g}] kg, got {propellant_kg!r}"
            )
        m_p = propellant_kg
        m = self.m_s + m_p
        h_p = m_p / (self.rho_p * math.pi * self.r_t**2)  # eq. 2.4
        h_cm = (self.m_s * self.h_s + m_p * h_p) / (2.0 * m)  # eq. 2.5
        # eq. 2.2 for the propellant column about its own centre
        I_p_xx = 0.25 * m_p * self.r_t**2 + m_p * h_p**2 / 12.0
        I_p_zz = 0.5 * m_p * self.r_t**2
        # eq. 2.6: parallel-axis shift to the common centre of mass
        I_xx = (
            self.I_s_xx
            + self.m_s * (0.5 * self.h_s - h_cm) ** 2
            + I_p_xx
            + m_p * (0.5 * h_p - h_cm) ** 2
        )
        I_zz = self.I_s_zz + I_p_zz
        return MassProperties(
            mass_kg=m,
            propellant_kg=m_p,
            h_cm_m=h_cm,
            I_xx_kg_m2=I_xx,
            I_yy_kg_m2=I_xx,
            I_zz_kg_m2=I_zz,
            propellant_height_m=h_p,
        )

    def at_fuel_fraction(self, fraction: float) -> MassProperties:
        """Mass properties at ``fraction`` (0..1) of a full tank (Table 2.1 columns)."""
        if not 0.0 <= fraction <= 1.0:
            raise ValueError(f"fraction must be in [0, 1], got {fraction!r}")
        return self.properties(fraction * self.capacity_kg)
