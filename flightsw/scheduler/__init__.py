"""Integer-tick scheduling: rate groups (divisor + offset), timing telemetry, ZOH/FOH lookup."""

from flightsw.scheduler.hold import foh_index, zoh_index
from flightsw.scheduler.rate_groups import NO_TICK, RateGroup, Scheduler

__all__ = ["NO_TICK", "RateGroup", "Scheduler", "foh_index", "zoh_index"]
