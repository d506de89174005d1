"""Successive passes for spherical gravity and sensor pointing (thesis 4.2.2, 4.2.3).

Pass 1 uses the nominal of the data as given (the thesis: the initial position at every
node). After each pass the caller's ``update`` refreshes the nominal from the solution
(LTV A_c(r_k), eq. 4.77; time-variant g(r_k), eq. 4.84; pointing axes, eq. 4.73) and the
next pass solves again, until ``|cost_j - cost_j-1| < cost_tolerance_m_s`` (Table 4.7:
1 mm/s for the MBP; 1 m/s suffices for the AP) or ``max_passes``.

Loose-to-tight pointing (4.2.2): the first pass has no attitude constraint (theta = 180 deg:
``n . tau >= -sigma`` is implied by ``||tau|| <= sigma``, so the layout stays the same);
then theta goes linearly from ``start_deg`` to its final value over ``steps`` passes, each
with the axes of the previous trajectory; when the previous trajectory already meets the final
theta about its new axes, the next pass goes straight to the final theta (the loose steps only
keep intermediate passes feasible).

Convergence is declared only between two *consecutive passes that both use the final theta*:
pass j (nominal updated from pass j-1) and pass j-1 (also at the final theta). A pass at a
looser or no pointing margin is never the reference of the cost change, so with pointing at
least two passes are made at the final theta (the AP: pass 1 loose, passes 2 and 3 final,
g(r_k) updated twice). Without pointing every pass is "at the final theta" and the test is
the thesis's (Table 4.7: pass 2 against pass 1).

At ``max_passes`` without convergence the last pass is returned with its own (checked)
status and ``IterationResult.converged = False``; the CLI prints and emits it
(``converged: false`` and a message). The status is kept, not mapped to MAX_ITER: the last
pass is a checked optimum of a convex problem about the previous pass's nominal, and
MAX_ITER means the *solver's* iteration limit. A caller that requires convergence tests
``converged``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from flightsw.guidance.problem import ProblemData
from flightsw.guidance.solver import GuidanceSolver, PassResult, Trajectory
from flightsw.guidance.status import SolveStatus


@dataclass(frozen=True)
class PointingSchedule:
    """theta per pass [rad]: pi (off), then linear from start to final over ``steps``."""

    final_rad: float
    start_rad: float = math.radians(90.0)
    steps: int = 3

    def theta_rad(self, pass_index: int) -> float:
        """theta for pass ``pass_index`` (0-based)."""
        if pass_index == 0:
            return math.pi
        start = max(self.start_rad, self.final_rad)
        if self.steps <= 1 or pass_index >= self.steps:
            return self.final_rad
        f = (pass_index - 1) / (self.steps - 1)
        return start + f * (self.final_rad - start)

    def is_final(self, pass_index: int) -> bool:
        return self.theta_rad(pass_index) == self.final_rad


@dataclass
class IterationResult:
    """All passes of one phase; ``final`` is the last pass, ``converged`` its criterion."""

    passes: list[PassResult] = field(default_factory=list)
    converged: bool = False
    #: pointing margin theta used by each pass [rad] (pi = off / no pointing)
    thetas_rad: list[float] = field(default_factory=list)

    @property
    def message(self) -> str:
        """Why the result is not a converged, usable plan ("" when it is)."""
        if self.passes and self.final.message:
            return self.final.message
        if self.passes and self.final.status.usable and not self.converged:
            return (
                f"not converged: |change of cost| stayed above the tolerance after "
                f"{len(self.passes)} passes (max_passes)"
            )
        return ""

    @property
    def final(self) -> PassResult:
        return self.passes[-1]

    @property
    def status(self) -> SolveStatus:
        return self.final.status

    @property
    def trajectory(self) -> Trajectory | None:
        return self.final.trajectory

    @property
    def costs_m_s(self) -> list[float]:
        return [p.cost_m_s for p in self.passes]

    @property
    def solve_time_s(self) -> float:
        """Solver time summed over every pass [s]."""
        return sum(p.solve_time_s for p in self.passes)

    @property
    def solver_iterations(self) -> int:
        return sum(p.iterations for p in self.passes)


UpdateFn = Callable[[ProblemData, Trajectory], None]


def solve_successive(
    solver: GuidanceSolver,
    data: ProblemData,
    update: UpdateFn | None,
    *,
    cost_tolerance_m_s: float,
    max_passes: int,
    pointing: PointingSchedule | None = None,
) -> IterationResult:
    """Solve, refresh the nominal with ``update``, repeat until the cost settles.

    ``update(data, trajectory)`` writes the new nominal into ``data`` in place. With
    ``update=None`` and no pointing schedule one pass is made. ``data`` is modified.
    """
    out = IterationResult()
    stage = 0  # position in the pointing schedule
    for j in range(max_passes):
        theta = math.pi
        if pointing is not None:
            theta = pointing.theta_rad(stage)
            data.pointing_max_rad = theta
        res = solver.solve(data)
        out.passes.append(res)
        out.thetas_rad.append(theta)
        if not res.status.usable:
            return out
        if update is None and pointing is None:
            out.converged = True
            return out
        at_final = pointing is None or theta == pointing.final_rad
        # compare only with a previous pass made at the same, final, pointing margin
        if j > 0 and at_final and out.thetas_rad[-2] == theta:
            if abs(res.cost_m_s - out.passes[-2].cost_m_s) < cost_tolerance_m_s:
                out.converged = True
                return out
        if j == max_passes - 1:
            break  # keep ``data`` = the problem of the returned pass
        if update is not None:
            update(data, res.trajectory)
        stage += 1
        if pointing is not None and not pointing.is_final(stage):
            # the loose steps exist to keep each pass feasible (4.2.2); when the last
            # trajectory already meets the final margin about its own new axes, go there
            worst = max_pointing_angle_rad(res.trajectory, data)
            if worst <= pointing.final_rad:
                stage = pointing.steps
    return out


def max_pointing_angle_rad(traj: Trajectory, data: ProblemData) -> float:
    """Largest angle between the planned thrust and the pointing axes of ``data`` [rad]."""
    import numpy as np

    t = traj.thrust_N
    norm = np.linalg.norm(t, axis=1)
    cos = np.einsum("ki,ki->k", t, data.pointing_axes) / np.maximum(norm, 1e-300)
    return float(np.arccos(np.clip(cos, -1.0, 1.0)).max())
