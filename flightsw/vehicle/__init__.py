"""Vehicle model of ESA's Lunar Lander (thesis 2.4): mass properties, RCS, main engine."""

from flightsw.vehicle.engine import EngineLimits
from flightsw.vehicle.mass_model import MassModel, MassProperties
from flightsw.vehicle.rcs import RcsLayout

__all__ = ["EngineLimits", "MassModel", "MassProperties", "RcsLayout"]
