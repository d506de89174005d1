"""Integer tick clock and rate groups (design.md; thesis Appendix A.3, 8.4, 7.1.2, 7.2.2).

One integer tick counter drives everything. A rate group runs on the ticks with
``tick % divisor == offset`` (F Prime's RateGroupDriver: a divisor and an offset per group),
``divisor = tick_rate_hz / rate_hz`` exactly. Seconds are derived as ``tick / tick_rate_hz``
and never accumulated, so a 712 s flight at 150 Hz ends at exactly ``106800 / 150`` s
(Appendix A.3 shows the drift that summing ``dt`` produces).

Which groups are due is read from a dispatch table over one hyperperiod (the least common
multiple of the divisors), built once at construction: a step does one modulo and one
table read, no allocation.

Telemetry (read-only attributes, not used by any control decision so runs stay
deterministic):

- ``cycle_slips``: ticks on which the work did not finish within one tick period, plus
  ticks the driver skipped (the packet tick jumped by more than one);
- ``ticks_missed``: the skipped ticks alone; ``overruns``: the late ticks alone;
- ``group_slips[i]``: runs of group ``i`` that took longer than the group's period;
- ``worst_step_time_s`` / ``group_worst_time_s[i]``: the longest wall time of a tick / a
  group run, from ``time.perf_counter_ns`` (or the injected ``clock_ns``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from flightsw.mission.flightsw_config import RATE_GROUP_NAMES, FlightSwConfig

#: A tick that never ran: ``last_tick`` before the first step.
NO_TICK = -1


@dataclass(frozen=True)
class RateGroup:
    """One rate group: ``index`` (bit ``1 << index`` of the due mask), ``divisor`` and
    ``offset`` [ticks]; ``rate_hz = tick_rate_hz / divisor``."""

    name: str
    index: int
    divisor: int
    offset: int

    @property
    def bit(self) -> int:
        """Bit of this group in :meth:`Scheduler.due_mask`."""
        return 1 << self.index

    def is_due(self, tick: int) -> bool:
        """True on the ticks this group runs."""
        return tick % self.divisor == self.offset


class Scheduler:
    """Tick counter, rate-group dispatch and timing telemetry.

    ``groups`` are ``(name, divisor, offset)`` in execution order; at most 31.
    ``clock_ns``: the wall clock of the timing telemetry [ns] (``time.perf_counter_ns``;
    a test injects a fake one to exercise the overrun and slip paths deterministically).
    """

    def __init__(
        self,
        tick_rate_hz: int,
        groups: list[tuple[str, int, int]],
        *,
        clock_ns: Callable[[], int] = time.perf_counter_ns,
    ) -> None:
        if tick_rate_hz < 1:
            raise ValueError("tick_rate_hz must be a positive integer")
        if not 1 <= len(groups) <= 31:
            raise ValueError("between 1 and 31 rate groups")
        self.tick_rate_hz = int(tick_rate_hz)
        self._clock_ns = clock_ns
        self.tick_period_ns = 1_000_000_000 // self.tick_rate_hz
        built: list[RateGroup] = []
        for i, (name, divisor, offset) in enumerate(groups):
            if divisor < 1 or not 0 <= offset < divisor:
                raise ValueError(
                    f"rate group {name!r}: need divisor >= 1 and 0 <= offset < divisor"
                )
            built.append(RateGroup(name, i, int(divisor), int(offset)))
        self.groups: tuple[RateGroup, ...] = tuple(built)
        self._by_name = {g.name: g for g in built}
        self.hyperperiod = math.lcm(*(g.divisor for g in built))
        table = np.zeros(self.hyperperiod, dtype=np.int64)
        for phase in range(self.hyperperiod):
            m = 0
            for g in built:
                if phase % g.divisor == g.offset:
                    m |= g.bit
            table[phase] = m
        self._table = table
        self._table_list = [int(x) for x in table]  # plain ints: no numpy scalar per step
        n = len(built)
        self.group_runs = np.zeros(n, dtype=np.int64)
        self.group_slips = np.zeros(n, dtype=np.int64)
        self.group_worst_time_s = np.zeros(n)
        self._group_period_ns = [g.divisor * self.tick_period_ns for g in built]
        self._group_t0 = [0] * n
        self.reset()

    @classmethod
    def from_config(cls, cfg: FlightSwConfig) -> Scheduler:
        """The four groups of the ``[flightsw]`` table, in :data:`RATE_GROUP_NAMES` order."""
        groups = []
        for name in RATE_GROUP_NAMES:
            g = getattr(cfg.rate_groups, name)
            groups.append((name, cfg.tick_rate_hz // g.rate_hz, g.offset_ticks))
        return cls(cfg.tick_rate_hz, groups)

    # -- clock ---------------------------------------------------------------------------
    def reset(self, tick: int = 0) -> None:
        """Restart at ``tick`` (the next :meth:`begin` expects exactly this tick) and clear
        the telemetry counters."""
        self.expected_tick = int(tick)
        self.tick = int(tick)
        self.last_tick = NO_TICK
        self.cycle_slips = 0
        self.ticks_missed = 0
        self.overruns = 0
        self.ticks_run = 0
        self.worst_step_time_s = 0.0
        self.last_step_time_s = 0.0
        self._t0_ns = 0
        self.group_runs[:] = 0
        self.group_slips[:] = 0
        self.group_worst_time_s[:] = 0.0

    def group(self, name: str) -> RateGroup:
        """The rate group called ``name`` (build-time lookup)."""
        return self._by_name[name]

    def time_s(self, tick: int) -> float:
        """Seconds since tick 0: ``tick / tick_rate_hz`` (derived, never accumulated)."""
        return tick / self.tick_rate_hz

    def ticks_from_seconds(self, t_s: float) -> int:
        """The tick count of a duration ``t_s`` that must be a whole number of ticks
        (configuration time; raises ``ValueError`` otherwise)."""
        n = round(t_s * self.tick_rate_hz)
        if abs(n - t_s * self.tick_rate_hz) > 1e-9 * max(1.0, abs(n)):
            raise ValueError(f"{t_s!r} s is not a whole number of {self.tick_rate_hz} Hz ticks")
        return int(n)

    def due_mask(self, tick: int) -> int:
        """Bit mask of the groups due on ``tick`` (bit ``group.index``)."""
        return self._table_list[tick % self.hyperperiod]

    # -- one tick ------------------------------------------------------------------------
    def begin(self, tick: int) -> int:
        """Start tick ``tick``; returns the due mask. A tick that is not the expected one
        (the driver skipped ticks) counts the skipped ticks as cycle slips; a repeated or
        older tick runs nothing (mask 0) and counts one slip."""
        self._t0_ns = self._clock_ns()
        if tick != self.expected_tick:
            if tick < self.expected_tick:
                self.cycle_slips += 1
                return 0
            skipped = tick - self.expected_tick
            self.ticks_missed += skipped
            self.cycle_slips += skipped
        self.tick = tick
        self.expected_tick = tick + 1
        self.last_tick = tick
        self.ticks_run += 1
        return self._table_list[tick % self.hyperperiod]

    def end(self) -> float:
        """Finish the current tick; returns its wall time [s] and updates the telemetry."""
        dt_ns = self._clock_ns() - self._t0_ns
        if dt_ns > self.tick_period_ns:
            self.overruns += 1
            self.cycle_slips += 1
        dt = dt_ns * 1e-9
        self.last_step_time_s = dt
        if dt > self.worst_step_time_s:
            self.worst_step_time_s = dt
        return dt

    def group_begin(self, index: int) -> None:
        """Mark the start of group ``index``'s work in this tick."""
        self._group_t0[index] = self._clock_ns()

    def group_end(self, index: int) -> None:
        """Mark the end of group ``index``'s work; updates its run count, worst time, slips."""
        dt_ns = self._clock_ns() - self._group_t0[index]
        self.group_runs[index] += 1
        if dt_ns > self._group_period_ns[index]:
            self.group_slips[index] += 1
        dt = dt_ns * 1e-9
        if dt > self.group_worst_time_s[index]:
            self.group_worst_time_s[index] = dt
