"""Which guidance command is in force: ZOH / FOH node lookup by integer arithmetic.

A plan that starts at tick ``t0_tick`` with nodes every ``node_ticks`` ticks holds control
``k`` on ``[t0 + k node_ticks, t0 + (k+1) node_ticks)`` (ZOH, thesis 4.1.3). The index is
``(tick - t0_tick) // node_ticks``, clamped to ``[0, n_intervals - 1]``; the FOH fraction
is ``remainder / node_ticks`` with an exact integer remainder. Float time never enters,
so the switch happens on exactly the same tick in every run (thesis Appendix A.3).
"""

from __future__ import annotations


def zoh_index(tick: int, t0_tick: int, node_ticks: int, n_intervals: int) -> int:
    """Interval ``k`` whose ZOH control is in force at ``tick`` (clamped to the plan)."""
    k = (tick - t0_tick) // node_ticks
    if k < 0:
        return 0
    if k >= n_intervals:
        return n_intervals - 1
    return k


def foh_index(tick: int, t0_tick: int, node_ticks: int, n_intervals: int) -> tuple[int, int]:
    """``(k, remainder)``: the interval and the ticks elapsed in it (``0 <= remainder <=
    node_ticks``); before the plan ``(0, 0)``, after it ``(n_intervals - 1, node_ticks)``.
    The FOH weight of node ``k + 1`` is ``remainder / node_ticks``."""
    d = tick - t0_tick
    if d <= 0:
        return 0, 0
    k, rem = divmod(d, node_ticks)
    if k >= n_intervals:
        return n_intervals - 1, node_ticks
    return k, rem
