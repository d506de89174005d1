"""pinpoint flight software: scheduler, navigation, guidance and control as it would fly.

Import rules (docs/architecture.md): flightsw imports numpy, scipy (offline design only),
the solver packages and itself; never ``ground_sim``, ``codegen`` or cvxpy.
"""

__version__ = "0.1.0"
