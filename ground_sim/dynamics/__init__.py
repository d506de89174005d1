"""6-DOF vehicle dynamics of the truth model (thesis 3.5, 3.6)."""

from ground_sim.dynamics.state import STATE_SIZE, TruthState

__all__ = ["STATE_SIZE", "TruthState"]
