"""Exit codes of the generated solvers (ECOS, QOCO, QOCOGEN) mapped onto ``SolveStatus``.

Generated code returns the solver's own integers (``cpg_info.status``), not strings; the
tables below are the solvers' headers (ECOS ``ecos.h``, QOCO ``enums.h``).
"""

from __future__ import annotations

from flightsw.guidance.status import ECOS_EXIT_STATUS, SolveStatus

#: ECOS exit codes: one table for the Python package and the generated code (status.py).
ECOS_STATUS = ECOS_EXIT_STATUS

#: QOCO exit codes (enums.h): 0 unsolved, 1 solved, 2 solved inaccurate, 3 numerical
#: error, 4 max iterations. QOCO has no infeasibility detection: an infeasible problem
#: ends with 3 (or 4); see :func:`map_status`.
QOCO_STATUS = {
    0: SolveStatus.NUMERIC,
    1: SolveStatus.OK,
    2: SolveStatus.OK_INACCURATE,
    3: SolveStatus.NUMERIC,
    4: SolveStatus.MAX_ITER,
}

#: Scaled primal residual above which a failed QOCO solve is reported as infeasible.
QOCO_INFEASIBLE_PRES = 1e-3


def map_status(solver: str, code: int, primal_residual: float) -> SolveStatus:
    """Map a generated solver's own integer status to :class:`SolveStatus`.

    ``solver`` is ``ecos``, ``qoco`` or ``qocogen``. For QOCO, a numerical-error or
    max-iteration exit whose final primal residual (scaled units) is still above
    :data:`QOCO_INFEASIBLE_PRES` means no iterate came near the feasible set: reported
    as INFEASIBLE (QOCO gives no certificate; ECOS does).
    """
    if solver == "ecos":
        return ECOS_STATUS.get(int(code), SolveStatus.NUMERIC)
    st = QOCO_STATUS.get(int(code), SolveStatus.NUMERIC)
    if st in (SolveStatus.NUMERIC, SolveStatus.MAX_ITER) and not (
        primal_residual <= QOCO_INFEASIBLE_PRES
    ):
        return SolveStatus.INFEASIBLE
    return st
