"""Navigation (thesis 8.3, 8.4): the 10-state EKF and the tracker-input low-pass filter."""

from flightsw.navigation.ekf import N_STATE, Ekf, NavFlags, NavPhase
from flightsw.navigation.lowpass import FirstOrderLowPass

__all__ = ["N_STATE", "Ekf", "FirstOrderLowPass", "NavFlags", "NavPhase"]
