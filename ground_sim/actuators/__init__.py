"""Actuator models of the truth side: main engine and RCS (thesis 2.4, 7.3)."""

from ground_sim.actuators.command import ActuatorInput
from ground_sim.actuators.engine import MainEngine
from ground_sim.actuators.rcs import RcsActuator

__all__ = ["ActuatorInput", "MainEngine", "RcsActuator"]
