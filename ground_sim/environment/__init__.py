"""Lunar environment of the truth model: GRAIL gravity, DE421 third bodies, Moon orientation."""

from ground_sim.environment.gravity_field import GravityField, load_gravity_field
from ground_sim.environment.spherical_harmonics import (
    SphericalHarmonicGravity,
    point_mass_accel,
)

__all__ = [
    "GravityField",
    "SphericalHarmonicGravity",
    "load_gravity_field",
    "point_mass_accel",
]
