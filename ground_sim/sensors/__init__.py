"""Sensor models of the truth side (thesis 8.1, eqs. 8.12/8.13, Tables 8.1-8.3)."""

from ground_sim.sensors.imu import Imu, ImuSample
from ground_sim.sensors.position import PositionSample, VisualNavigation
from ground_sim.sensors.star_tracker import StarTracker, StarTrackerSample
from ground_sim.sensors.streams import sensor_generator

__all__ = [
    "Imu",
    "ImuSample",
    "PositionSample",
    "StarTracker",
    "StarTrackerSample",
    "VisualNavigation",
    "sensor_generator",
]
