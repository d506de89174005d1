"""Time keeping of the truth model (thesis A.3): integer ticks, epochs and time scales."""

from ground_sim.timekeeping.epoch import Epoch, parse_epoch_utc
from ground_sim.timekeeping.ticks import TickClock

__all__ = ["Epoch", "TickClock", "parse_epoch_utc"]
