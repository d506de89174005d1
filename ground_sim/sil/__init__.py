"""Software-in-the-loop harness: truth model <-> flight software (thesis Fig. A.2, issue 6)."""

from ground_sim.sil.bridge import CommandBridge, PacketBridge, tick_ratio
from ground_sim.sil.flight import FlightRecord, GateState, SilOptions, fly, scenario_with

__all__ = [
    "CommandBridge",
    "FlightRecord",
    "GateState",
    "PacketBridge",
    "SilOptions",
    "fly",
    "scenario_with",
    "tick_ratio",
]
