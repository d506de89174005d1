"""DPP-compliant parametrised cvxpy problems equal to the flight (sparse) transcription.

The structure (which constraints, N, dt, units) is fixed by a
:class:`~flightsw.guidance.generated_layout.ProblemSpec`; every value that changes between
solves is a ``cp.Parameter`` whose name, shape and fill rule come from
``flightsw.guidance.generated_layout`` (one place, shared with the flight backend).
Products of two physical parameters are precomputed into one parameter there, so every
product here is parameter x variable (DPP). Units are the non-dimensional ones of
:class:`~flightsw.guidance.generated_layout.Scaling`; see that module for the equations.
"""

from __future__ import annotations

from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from flightsw.guidance.generated_layout import (
    ParameterFiller,
    PhysicalInputs,
    ProblemSpec,
    parameter_shapes,
    variable_shapes,
)


@dataclass
class GuidanceProblem:
    """A built cvxpy problem with its parameters and variables by C name."""

    spec: ProblemSpec
    problem: cp.Problem
    params: dict[str, cp.Parameter]
    variables: dict[str, cp.Variable]

    def set_values(self, filler: ParameterFiller) -> None:
        """Copy the filler's buffers into the cvxpy parameters."""
        for name, p in self.params.items():
            p.value = filler.shaped(name)

    def set_inputs(self, inp: PhysicalInputs) -> ParameterFiller:
        """Fill from physical inputs (SI) and set the parameters; returns the filler."""
        filler = ParameterFiller(self.spec)
        filler.fill(inp)
        self.set_values(filler)
        return filler


def build_problem(spec: ProblemSpec) -> GuidanceProblem:
    """Build the DPP problem for ``spec`` (thesis Tables 4.3-4.5, sparse form, scaled)."""
    n, h = spec.n_steps, spec.h
    params = {name: cp.Parameter(shape, name=name) for name, shape in parameter_shapes(spec).items()}
    vs = {name: cp.Variable(shape, name=name) for name, shape in variable_shapes(spec).items()}
    r, v, z, tau, sig = vs["r"], vs["v"], vs["z"], vs["tau"], vs["sigma"]
    x0, xf = params["x0"], params["xf"]
    cons: list[cp.Constraint] = [
        r[:, 0] == x0[0:3],
        v[:, 0] == x0[3:6],
        z[0] == x0[6],
        r[:, n] == xf[0:3],
        v[:, n] == xf[3:6],
    ]
    # dynamics (eqs. 4.30/4.31 or the LTV form of 4.77-4.79), all nodes at once
    acc = tau
    if spec.gravity == "uniform":
        acc = tau + cp.reshape(params["grav"], (3, 1), order="F") @ np.ones((1, n))
    elif spec.gravity == "per_node":
        acc = tau + params["grav"]
    if spec.ltv:
        ad, bd = params["ad"], params["bd"]
        ones3 = np.ones((3, 1))

        def row(p: cp.Parameter, i: int) -> cp.Expression:
            return ones3 @ p[i : i + 1, :]

        cons += [
            r[:, 1:]
            == cp.multiply(row(ad, 0), r[:, :-1])
            + cp.multiply(row(ad, 1), v[:, :-1])
            + cp.multiply(row(bd, 0), acc),
            v[:, 1:]
            == cp.multiply(row(ad, 2), r[:, :-1])
            + cp.multiply(row(ad, 3), v[:, :-1])
            + cp.multiply(row(bd, 1), acc),
        ]
    else:
        cons += [
            r[:, 1:] == r[:, :-1] + h * v[:, :-1] + (0.5 * h * h) * acc,
            v[:, 1:] == v[:, :-1] + h * acc,
        ]
    cons.append(z[1:] == z[:-1] - params["zrate"] * sig)
    # thrust cone (eq. 4.19)
    cons.append(cp.SOC(sig, tau, axis=0))
    # slack bounds (eq. 4.16) and optional mass bounds (eq. 4.20) at the paired node
    zk = z[1:] if spec.slack_node == "end" else z[:-1]
    cons += [
        sig + cp.multiply(params["lo_z"], zk) >= params["lo_b"],
        sig + cp.multiply(params["hi_z"], zk) <= params["hi_b"],
    ]
    if spec.mass_bounds:
        cons += [zk >= params["zmin"], zk <= params["zmax"]]
    if spec.dry_mass:
        cons.append(z[n] >= params["zdry"])
    if spec.glide_slope:
        # ||r_xy - rf_xy|| <= cot(gamma) (r_z - rf_z), nodes 1..N (eq. 4.66)
        rxy = r[0:2, 1:] - cp.reshape(xf[0:2], (2, 1), order="F") @ np.ones((1, n))
        cons.append(cp.SOC(params["gs_cot"] * r[2, 1:] - params["gs_off"], rxy, axis=0))
    if spec.pointing:
        # n_k . tau_k >= cos(theta_k) sigma_k (eq. 4.71)
        cons.append(cp.sum(cp.multiply(params["pn"], tau), axis=0) >= cp.multiply(params["pc"], sig))
    prob = cp.Problem(cp.Minimize(h * cp.sum(sig)), cons)
    if not prob.is_dpp():
        raise AssertionError("generated guidance problem is not DPP")
    return GuidanceProblem(spec=spec, problem=prob, params=params, variables=vs)
