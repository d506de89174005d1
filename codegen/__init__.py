"""pinpoint code generation: cvxpygen C solvers for the fixed-size guidance problems.

Imports cvxpy/cvxpygen and the problem layout of flightsw.guidance; never ground_sim.
"""
