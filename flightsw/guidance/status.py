"""One status enum for every guidance solver backend (design.md, flightsw rules).

Every backend (ECOS, Clarabel, the generated C solvers of the codegen issue) maps its own
exit codes onto :class:`SolveStatus`. A solution is used only when the status is
:attr:`SolveStatus.OK` (or :attr:`SolveStatus.OK_INACCURATE`, at the caller's choice) *and*
the independent check of :mod:`flightsw.guidance.check` passes.
"""

from __future__ import annotations

import enum


class SolveStatus(enum.IntEnum):
    """Outcome of one guidance solve, the same for every backend.

    OK              solved to the backend's default tolerances, and checked
    OK_INACCURATE   solved to reduced tolerances (ECOS 10, Clarabel AlmostSolved)
    INFEASIBLE      primal infeasible (no trajectory meets the constraints)
    NUMERIC         numerical failure, or a claimed optimum that failed the independent check
    MAX_ITER        iteration limit reached
    TIME            time limit reached
    INPUT_REJECTED  non-finite or out-of-range input; no solver was called
    """

    OK = 0
    OK_INACCURATE = 1
    INFEASIBLE = 2
    NUMERIC = 3
    MAX_ITER = 4
    TIME = 5
    INPUT_REJECTED = 6

    @property
    def usable(self) -> bool:
        """True when the returned solution may be flown (OK or OK_INACCURATE)."""
        return self in (SolveStatus.OK, SolveStatus.OK_INACCURATE)

    @property
    def label(self) -> str:
        """Lower-case name used in JSON output, e.g. ``"infeasible"``."""
        return self.name.lower()


#: ECOS exit codes (ecos.h): 0 optimal, 10 optimal to reduced accuracy, 1/11 primal
#: infeasible (certificate found, full/reduced accuracy), 2/12 dual infeasible (primal
#: unbounded: impossible for this bounded problem, so a numerical failure), -1 max
#: iterations, -2 numerics (search direction unreliable), -3 outside the cone, -4
#: interrupted, -7 fatal; used by the ECOS package backend
#: (:mod:`flightsw.guidance.backends`) and the generated ECOS code alike.
ECOS_EXIT_STATUS: dict[int, SolveStatus] = {
    0: SolveStatus.OK,
    10: SolveStatus.OK_INACCURATE,
    1: SolveStatus.INFEASIBLE,
    11: SolveStatus.INFEASIBLE,
    2: SolveStatus.NUMERIC,
    12: SolveStatus.NUMERIC,
    -1: SolveStatus.MAX_ITER,
    -2: SolveStatus.NUMERIC,
    -3: SolveStatus.NUMERIC,
    -4: SolveStatus.NUMERIC,
    -7: SolveStatus.NUMERIC,
}
