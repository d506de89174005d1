"""Independent check of a returned solution (design.md: never trust a status alone).

It re-evaluates the *physical* problem (SI units, from :class:`ProblemData` and the
discretisation), not the conic data the solver saw: finiteness, dynamics residual
(eq. 4.32 step by step), boundary conditions (eqs. 4.6/4.7), thrust cone (eq. 4.19), slack
bounds (eq. 4.16), mass bounds (eq. 4.20), dry mass, glide slope (eq. 4.66) and pointing
(eq. 4.71). Every violation is normalised by the problem's own units (metres by the distance
to go, speeds by the largest speed, accelerations by V^2/L, z by its largest drop).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flightsw.guidance.discretisation import Discretisation
from flightsw.guidance.problem import Array, ProblemData, SlackNode
from flightsw.guidance.scaling import Scaling

#: default acceptance threshold on every normalised violation
CHECK_TOLERANCE = 1e-5


@dataclass
class CheckReport:
    """Normalised worst violations (0 = satisfied exactly); ``ok`` when all <= tolerance."""

    violations: dict[str, float] = field(default_factory=dict)
    tolerance: float = CHECK_TOLERANCE
    finite: bool = True

    @property
    def ok(self) -> bool:
        return self.finite and all(v <= self.tolerance for v in self.violations.values())

    @property
    def worst(self) -> tuple[str, float]:
        """Name and value of the largest violation."""
        if not self.violations:
            return ("none", 0.0)
        k = max(self.violations, key=self.violations.__getitem__)
        return k, self.violations[k]


def check_solution(
    data: ProblemData,
    disc: Discretisation,
    x: Array,
    u: Array,
    *,
    tolerance: float = CHECK_TOLERANCE,
) -> CheckReport:
    """Check states x (N+1, 7) [r m, v m/s, z] and controls u (N, 4) [tau, sigma m/s^2]."""
    rep = CheckReport(tolerance=tolerance)
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(u))):
        rep.finite = False
        return rep
    sc = Scaling.for_problem(data)
    L, V, Z, acc = sc.length_m, sc.speed_m_s, sc.z_unit, sc.accel_m_s2
    s = data.structure
    v = rep.violations
    unit = np.array([L, L, L, V, V, V, Z])
    pred = np.einsum("kij,kj->ki", disc.A, x[:-1]) + np.einsum("kij,kj->ki", disc.B, u) + disc.c
    v["dynamics"] = float(np.max(np.abs(x[1:] - pred) / unit))
    x0 = np.concatenate([data.r0_m, data.v0_m_s, [data.z0]])
    v["initial_state"] = float(np.max(np.abs(x[0] - x0) / unit))
    v["final_position"] = float(np.max(np.abs(x[-1, 0:3] - data.rf_m)) / L)
    v["final_velocity"] = float(np.max(np.abs(x[-1, 3:6] - data.vf_m_s)) / V)
    tau_norm = np.sqrt(np.einsum("ki,ki->k", u[:, 0:3], u[:, 0:3]))
    v["thrust_cone"] = float(np.max(tau_norm - u[:, 3])) / acc
    n = s.n_steps
    if s.slack_node is SlackNode.START:
        js, iz = np.arange(n), np.arange(n)
    else:
        js, iz = np.arange(n), np.arange(1, n + 1)
    t = data.t_nodes_s()
    z1, z2, mu1, mu2 = data.z_bounds(t[iz])
    z = x[iz, 6]
    sig = u[js, 3]
    v["slack_lower"] = float(np.max(mu1 * (1.0 - (z - z1)) - sig)) / acc
    v["slack_upper"] = float(np.max(sig - mu2 * (1.0 - (z - z2)))) / acc
    if s.mass_bounds:
        z1n, z2n, _, _ = data.z_bounds(t[1:])
        v["mass_bounds"] = float(max(np.max(x[1:, 6] - z1n), np.max(z2n - x[1:, 6]))) / Z
    if s.dry_mass_floor:
        v["dry_mass"] = max(0.0, math.log(data.dry_mass_kg) - float(x[-1, 6])) / Z
    if s.glide_slope:
        d = x[1:, 0:3] - data.rf_m
        horiz = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)
        v["glide_slope"] = float(np.max(horiz - d[:, 2] / math.tan(data.glide_slope_rad))) / L
    if s.pointing:
        along = np.einsum("ki,ki->k", data.pointing_axes, u[:, 0:3])
        v["pointing"] = float(np.max(u[:, 3] * math.cos(data.pointing_max_rad) - along)) / acc
    for key in list(v):
        v[key] = max(0.0, v[key])
    return rep
