"""Fixed-step RK4 on an integer tick grid (thesis A.3, eq. A.1).

The step is ``step_ticks`` ticks of ``1 / tick_rate_hz`` s and must divide every sensor
and flight-software period, so the integrator lands exactly on every sample and command
change. Time is the integer ``tick``; the step's start time is ``tick / tick_rate_hz`` (one
division, never a running sum), the stage times are ``t0 + h/2`` and ``t0 + h``. The held
inputs (command, mass properties) are the same in all four stages, k4 included. The
compiled arithmetic has no run-to-run variation: same inputs, bit-identical outputs.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ground_sim.dynamics.equations import (
    H_DIR,
    H_INERTIA,
    H_OMEGA_MOON,
    H_SIZE,
    derivative,
    hold_mass_properties,
    propagate,
    rk4_step,
)
from ground_sim.dynamics.mass_table import MassPropertyTable
from ground_sim.dynamics.model import EnvironmentModel
from ground_sim.dynamics.state import STATE_SIZE

Array = NDArray[np.float64]


class Rk4Integrator:
    """Steps the 15-element truth state ``y`` with held inputs ``held`` (``H_*`` layout)."""

    def __init__(
        self,
        env: EnvironmentModel,
        tick_rate_hz: int,
        step_ticks: int = 1,
        *,
        normalize_quaternion: bool = True,
    ) -> None:
        self.env = env
        self.tick_rate_hz = int(tick_rate_hz)
        self.step_ticks = int(step_ticks)
        self.normalize_quaternion = bool(normalize_quaternion)
        self.y = np.zeros(STATE_SIZE)
        self.held = np.zeros(H_SIZE)
        # harmless defaults for a bare integrator (no thrust, unit inertia, no lag);
        # TruthModel fills every entry before each step
        self.held[H_INERTIA : H_INERTIA + 3] = 1.0
        self.held[H_DIR + 2] = 1.0
        self.held[H_OMEGA_MOON] = env.omega_moon_rad_s
        self.tick = 0
        self._scratch = np.zeros(5 * STATE_SIZE + 6)
        self._scratch_mp = np.zeros(5 * STATE_SIZE + 6 + 4)
        self._dy = np.zeros(STATE_SIZE)
        self._args = env.kernel_args()
        self.approach_phase = False

    def use_approach_gravity(self, approach_phase: bool) -> None:
        """Select the main-braking (False) or approach-phase (True) gravity field."""
        if approach_phase != self.approach_phase:
            self._args = self.env.kernel_args(approach_phase)
            self.approach_phase = approach_phase

    @property
    def step_s(self) -> float:
        """Step size h [s] (derived from integers)."""
        return self.step_ticks / self.tick_rate_hz

    @property
    def t_s(self) -> float:
        """Current time [s] since PDI, ``tick / tick_rate_hz``."""
        return self.tick / self.tick_rate_hz

    def set_state(self, y: Array, tick: int = 0) -> None:
        self.y[:] = y
        self.tick = int(tick)

    def step(self) -> None:
        """Advance ``y`` by one step with the current ``held`` inputs."""
        t0 = self.tick / self.tick_rate_hz
        h = self.step_ticks / self.tick_rate_hz
        rk4_step(t0, h, self.y, self.held, *self._args, self._scratch, self.normalize_quaternion)
        self.tick += self.step_ticks

    def propagate(self, n_steps: int, mass_table: MassPropertyTable) -> None:
        """``n_steps`` steps with the current held command in one compiled loop; the mass
        properties (held inertia and engine arm) are refreshed from ``mass_table`` at every
        step's mid-point mass."""
        if n_steps <= 0:
            return
        self.tick = propagate(
            int(n_steps),
            self.tick,
            self.tick_rate_hz,
            self.step_ticks,
            self.y,
            self.held,
            *self._args,
            mass_table.values,
            mass_table.step_kg,
            mass_table.capacity_kg,
            self._scratch_mp,
            self.normalize_quaternion,
        )

    def hold_mass_properties(self, mass_table: MassPropertyTable) -> None:
        """Held thrust state, inertia and engine arm for the next step (as
        :meth:`propagate` does before every step)."""
        hold_mass_properties(
            self.step_s,
            self.y,
            self.held,
            mass_table.values,
            mass_table.step_kg,
            mass_table.capacity_kg,
            self._scratch_mp[-4:],
        )

    def derivative(self, t_s: float, y: Array) -> Array:
        """``f(t, y)`` with the current ``held`` inputs (for references such as DOP853)."""
        out = np.zeros(STATE_SIZE)
        derivative(
            t_s,
            np.ascontiguousarray(y, dtype=float),
            self.held,
            *self._args,
            self._scratch[5 * STATE_SIZE :],
            out,
        )
        return out
