"""The guidance plan the tracker follows: a fixed-capacity node buffer (thesis 4.1.3, 7.2).

Guidance (written in parallel, :mod:`flightsw.guidance`) fills one of these in place after
a solve; the tracker and the attitude command read it. Layout, for ``N`` intervals and
``N + 1`` nodes ``t_k = t0 + k dt``, ``k = 0..N``:

- ``r_m[k]``, ``v_m_s[k]``: planned position [m] and velocity [m/s] at node k, in
  :attr:`frame` (I: inertial, the MBP; L: landing site, velocity relative to the surface,
  the AP; see guidance's ``ProblemData.frame``);
- ``accel_m_s2[k]``: specific thrust ``tau_k = T/m`` [m/s^2] (the guidance control,
  eq. 4.22). With :attr:`hold` ``ZOH`` (the thesis, 4.1.3) ``tau_k``, ``k < N``, is held
  on ``[t_k, t_k+1)``; with ``FOH`` (design.md, "beyond the thesis") the ``N + 1`` node
  values are interpolated linearly;
- ``z_ln_kg[k]``: ``ln m`` of the planned mass (eq. 4.21);
- ``t0_tick``, ``node_ticks``: integer time of node 0 and the node spacing in scheduler
  ticks (``dt = node_ticks / tick_rate_hz``); ``t_s[k]`` is derived from them.

Every array is allocated once with ``capacity`` nodes; a fill is ``begin(...)``, writing
the rows ``[:n_nodes]``, then ``commit(status)``, which bumps :attr:`generation` so
consumers notice a new plan.
"""

from __future__ import annotations

import enum
import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: guidance SolveStatus code meaning "no plan yet" (outside the solver enum's range)
NO_STATUS = 255


class PlanFrame(enum.IntEnum):
    """Frame of a plan's vectors."""

    I = 0
    L = 1


class ControlHold(enum.IntEnum):
    """How the plan's controls are held between nodes."""

    ZOH = 0
    FOH = 1


class GuidancePlan:
    """Fixed-capacity guidance plan (module docstring). ``tick_rate_hz`` converts ticks
    to seconds for :attr:`t_s`."""

    def __init__(self, capacity: int, tick_rate_hz: int) -> None:
        if capacity < 2:
            raise ValueError("capacity must be at least 2 nodes")
        self.capacity = int(capacity)
        self.tick_rate_hz = int(tick_rate_hz)
        self.t_s = np.zeros(capacity)
        self.r_m = np.zeros((capacity, 3))
        self.v_m_s = np.zeros((capacity, 3))
        self.accel_m_s2 = np.zeros((capacity, 3))
        self.z_ln_kg = np.zeros(capacity)
        self.n_intervals = 0
        self.t0_tick = 0
        self.node_ticks = 1
        self.frame = PlanFrame.I
        self.hold = ControlHold.ZOH
        self.status = NO_STATUS
        self.generation = 0
        self.valid = False

    @property
    def n_nodes(self) -> int:
        """``N + 1`` nodes of the current plan."""
        return self.n_intervals + 1

    @property
    def dt_s(self) -> float:
        """Node spacing [s]."""
        return self.node_ticks / self.tick_rate_hz

    @property
    def end_tick(self) -> int:
        """Tick of the last node ``t_N``."""
        return self.t0_tick + self.n_intervals * self.node_ticks

    def begin(
        self,
        n_intervals: int,
        t0_tick: int,
        node_ticks: int,
        frame: PlanFrame,
        hold: ControlHold = ControlHold.ZOH,
    ) -> None:
        """Start a fill of ``n_intervals`` intervals; the plan is invalid until
        :meth:`commit`. Raises ``ValueError`` when it does not fit the capacity."""
        if not 1 <= n_intervals <= self.capacity - 1:
            raise ValueError(f"n_intervals must be in [1, {self.capacity - 1}], got {n_intervals}")
        if node_ticks < 1:
            raise ValueError("node_ticks must be >= 1")
        self.valid = False
        self.n_intervals = int(n_intervals)
        self.t0_tick = int(t0_tick)
        self.node_ticks = int(node_ticks)
        self.frame = PlanFrame(frame)
        self.hold = ControlHold(hold)

    def commit(self, status: int = 0) -> bool:
        """Finish a fill: derive ``t_s``, check the rows are finite, record ``status`` and
        bump :attr:`generation`. Returns whether the plan is valid (finite)."""
        n = self.n_nodes
        for k in range(n):
            self.t_s[k] = (self.t0_tick + k * self.node_ticks) / self.tick_rate_hz
        n_u = n if self.hold == ControlHold.FOH else n - 1
        finite = (
            math.isfinite(float(self.r_m[:n].sum()))
            and math.isfinite(float(self.v_m_s[:n].sum()))
            and math.isfinite(float(self.accel_m_s2[:n_u].sum()))
        )
        if self.hold == ControlHold.ZOH:
            self.accel_m_s2[n - 1] = self.accel_m_s2[n - 2]  # hold the last control past t_N
        self.status = int(status)
        self.valid = finite
        self.generation += 1
        return finite

    def copy_from(self, other: GuidancePlan) -> None:
        """Copy another plan's content in place (same or larger capacity)."""
        n = other.n_nodes
        self.begin(other.n_intervals, other.t0_tick, other.node_ticks, other.frame, other.hold)
        self.r_m[:n] = other.r_m[:n]
        self.v_m_s[:n] = other.v_m_s[:n]
        self.accel_m_s2[:n] = other.accel_m_s2[:n]
        self.z_ln_kg[:n] = other.z_ln_kg[:n]
        self.commit(other.status)
