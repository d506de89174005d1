"""Convex powered-descent guidance (thesis ch. 4): problem, transcription, solvers, phases."""

from flightsw.guidance.status import SolveStatus

__all__ = ["SolveStatus"]
