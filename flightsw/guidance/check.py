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
from flightsw.guidance.problem import Array, ProblemData, ProblemStructure, SlackNode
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

    def copy(self) -> CheckReport:
        """An independent snapshot (the solver's checker refills its report every call)."""
        return CheckReport(dict(self.violations), self.tolerance, self.finite)


class SolutionChecker:
    """The independent check with every work array allocated once for a structure.

    :meth:`check` writes into its own buffers and refills one :class:`CheckReport` (the
    same object every call; its ``violations`` dict has fixed keys for the structure).
    Left per call: the Python floats of the violation values and numpy's small reduction
    results (a few hundred bytes), no (N)-sized arrays.
    """

    def __init__(self, structure: ProblemStructure, *, tolerance: float = CHECK_TOLERANCE) -> None:
        s = structure
        n = s.n_steps
        self.structure = s
        self.report = CheckReport(tolerance=tolerance)
        names = ["dynamics", "initial_state", "final_position", "final_velocity"]
        names += ["thrust_cone", "slack_lower", "slack_upper"]
        names += ["mass_bounds"] if s.mass_bounds else []
        names += ["dry_mass"] if s.dry_mass_floor else []
        names += ["glide_slope"] if s.glide_slope else []
        names += ["pointing"] if s.pointing else []
        self.report.violations.update(dict.fromkeys(names, 0.0))
        self._scaling = Scaling.for_problem_shape()
        self._unit = np.zeros(7)
        self._unit_full = np.zeros((n, 7))  # broadcast ufuncs with out= buffer; copyto not
        self._x0 = np.zeros(7)
        self._pred = np.zeros((n, 7))
        self._tmp = np.zeros((n, 7))
        self._n1 = np.zeros(n)
        self._n2 = np.zeros(n)
        self._t = np.zeros(n + 1)
        self._ti = np.zeros(n)
        self._zb = tuple(np.zeros(n) for _ in range(4))
        self._d = np.zeros((n, 3))
        if s.slack_node is SlackNode.START:
            self._iz = np.arange(n)
        else:
            self._iz = np.arange(1, n + 1)

    def check(self, data: ProblemData, disc: Discretisation, x: Array, u: Array) -> CheckReport:
        """Check states x (N+1, 7) [r m, v m/s, z] and controls u (N, 4) [tau, sigma m/s^2]."""
        rep = self.report
        v = rep.violations
        for key in v:
            v[key] = 0.0
        rep.finite = bool(np.isfinite(x).all() and np.isfinite(u).all())
        if not rep.finite:
            return rep
        sc = self._scaling
        sc.update(data)
        L, V, Z, acc = sc.length_m, sc.speed_m_s, sc.z_unit, sc.accel_m_s2
        s = data.structure
        unit = self._unit
        unit[0:3], unit[3:6], unit[6] = L, V, Z
        # dynamics residual (eq. 4.32): x_k+1 - (A_k x_k + B_k u_k + c_k), per unit
        pred, tmp = self._pred, self._tmp
        np.einsum("kij,kj->ki", disc.A, x[:-1], out=pred)
        np.einsum("kij,kj->ki", disc.B, u, out=tmp)
        pred += tmp
        pred += disc.c
        np.subtract(x[1:], pred, out=tmp)
        np.abs(tmp, out=tmp)
        np.copyto(self._unit_full, unit)
        tmp /= self._unit_full
        v["dynamics"] = float(tmp.max())
        x0 = self._x0
        x0[0:3], x0[3:6], x0[6] = data.r0_m, data.v0_m_s, data.z0
        x0 -= x[0]
        np.abs(x0, out=x0)
        x0 /= unit
        v["initial_state"] = float(x0.max())
        v["final_position"] = max(abs(float(x[-1, i]) - float(data.rf_m[i])) for i in range(3)) / L
        v["final_velocity"] = (
            max(abs(float(x[-1, 3 + i]) - float(data.vf_m_s[i])) for i in range(3)) / V
        )
        # thrust cone (eq. 4.19)
        tau_norm = np.einsum("ki,ki->k", u[:, 0:3], u[:, 0:3], out=self._n1)
        np.sqrt(tau_norm, out=tau_norm)
        tau_norm -= u[:, 3]
        v["thrust_cone"] = float(tau_norm.max()) / acc
        # slack bounds (eq. 4.16) at the pairing of the structure
        t = data.t_nodes_s(out=self._t)
        ti = np.take(t, self._iz, out=self._ti, mode="clip")
        z1, z2, mu1, mu2 = data.z_bounds(ti, out=self._zb)
        w = self._n2
        # mu1 (1 - (z - z1)) - sigma <= 0
        np.take(x[:, 6], self._iz, out=w, mode="clip")
        np.subtract(z1, w, out=z1)  # z1 - z
        z1 += 1.0
        z1 *= mu1
        z1 -= u[:, 3]
        v["slack_lower"] = float(z1.max()) / acc
        # sigma - mu2 (1 - (z - z2)) <= 0
        np.subtract(z2, w, out=z2)
        z2 += 1.0
        z2 *= mu2
        np.subtract(u[:, 3], z2, out=z2)
        v["slack_upper"] = float(z2.max()) / acc
        if s.mass_bounds:
            z1n, z2n, _, _ = data.z_bounds(t[1:], out=self._zb)
            z1n -= x[1:, 6]
            np.negative(z1n, out=z1n)  # z - z1
            z2n -= x[1:, 6]  # z2 - z
            v["mass_bounds"] = max(float(z1n.max()), float(z2n.max())) / Z
        if s.dry_mass_floor:
            v["dry_mass"] = max(0.0, math.log(data.dry_mass_kg) - float(x[-1, 6])) / Z
        if s.glide_slope:
            d = np.subtract(x[1:, 0:3], data.rf_m, out=self._d)
            horiz = np.hypot(d[:, 0], d[:, 1], out=self._n1)
            np.multiply(d[:, 2], 1.0 / math.tan(data.glide_slope_rad), out=self._n2)
            horiz -= self._n2
            v["glide_slope"] = float(horiz.max()) / L
        if s.pointing:
            along = np.einsum("ki,ki->k", data.pointing_axes, u[:, 0:3], out=self._n1)
            np.multiply(u[:, 3], math.cos(data.pointing_max_rad), out=self._n2)
            self._n2 -= along
            v["pointing"] = float(self._n2.max()) / acc
        for key in v:
            if v[key] < 0.0:
                v[key] = 0.0
        return rep


def check_solution(
    data: ProblemData,
    disc: Discretisation,
    x: Array,
    u: Array,
    *,
    tolerance: float = CHECK_TOLERANCE,
) -> CheckReport:
    """Check states x (N+1, 7) [r m, v m/s, z] and controls u (N, 4) [tau, sigma m/s^2].

    One-off form (builds a :class:`SolutionChecker`); the solver keeps its own checker.
    """
    return SolutionChecker(data.structure, tolerance=tolerance).check(data, disc, x, u)
