"""DPP-compliant parametrised cvxpy problems equal to the flight sparse transcription.

For a :class:`~flightsw.guidance.problem.ProblemStructure` (N, gravity model, options) this
builds the problem of :mod:`flightsw.guidance.sparse` (thesis Tables 4.3-4.5 with the
states kept as variables, scaled as :mod:`flightsw.guidance.scaling`) with every number
that changes between solves a ``cp.Parameter``; names, shapes and meaning are those of
:mod:`flightsw.guidance.generated_layout` (shared with the flight backend). Every product
is parameter x variable (products of physical parameters are single parameters already),
so the problem is DPP and cvxpygen accepts it. The phases map to structures as

* standalone: ``gravity = uniform`` (eqs. 4.23, 4.30/4.31), options from the TOML;
* MBP: ``gravity = ltv`` (eq. 4.77; per-node discretised dynamics are parameters), no
  glide slope, dry-mass floor;
* AP: ``gravity = time_variant`` (eq. 4.84; per-node g in ``chat``), glide slope,
  per-node pointing axis/cos theta (eqs. 4.66, 4.71/4.73), dry-mass floor.
"""

from __future__ import annotations

from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from flightsw.guidance.generated_layout import (
    ParameterFiller,
    parameter_shapes,
    slack_z_nodes,
    variable_shapes,
)
from flightsw.guidance.model import ScaledModel
from flightsw.guidance.problem import ProblemData, ProblemStructure


@dataclass
class GuidanceProblem:
    """A built cvxpy problem with its parameters and variables by C name."""

    structure: ProblemStructure
    problem: cp.Problem
    params: dict[str, cp.Parameter]
    variables: dict[str, cp.Variable]

    def set_values(self, filler: ParameterFiller) -> None:
        """Copy the filler's buffers into the cvxpy parameters."""
        for name, p in self.params.items():
            p.value = filler.shaped(name)

    def set_data(self, data: ProblemData) -> tuple[ScaledModel, ParameterFiller]:
        """Scale ``data`` with the flight model and set every parameter."""
        model = ScaledModel(self.structure)
        model.fill(data)
        filler = ParameterFiller(self.structure)
        filler.fill(model)
        self.set_values(filler)
        return model, filler

    def delta_v_m_s(self, model: ScaledModel) -> float:
        """Cost of the current solution in m/s (dt sum sigma, eq. 4.33)."""
        return float(self.problem.value) * model.scaling.speed_m_s


def build_problem(structure: ProblemStructure) -> GuidanceProblem:
    """The DPP problem for ``structure`` (sparse form, scaled; see module docstring)."""
    st = structure
    params = {k: cp.Parameter(s, name=k) for k, s in parameter_shapes(st).items()}
    vs = {k: cp.Variable(s, name=k) for k, s in variable_shapes(st).items()}
    r, v, z, tau, sig = vs["rs"], vs["vs"], vs["zs"], vs["taus"], vs["sigmas"]
    P = params
    x0, xf = P["x0s"], P["xfs"]
    cons: list[cp.Constraint] = [
        r[:, 0] == x0[0:3],
        v[:, 0] == x0[3:6],
        z[0] == x0[6],
        r[:, -1] == xf[0:3],
        v[:, -1] == xf[3:6],
    ]
    ad, ch = P["adiag"], P["chat"]
    vr = cp.multiply(ad[3:6, :], v[:, :-1]) + cp.multiply(P["bvt"], tau) + ch[3:6, :]
    if "avr" in P:
        vr = vr + cp.multiply(P["avr"], r[:, :-1])
    cons += [
        r[:, 1:]
        == cp.multiply(ad[0:3, :], r[:, :-1])
        + cp.multiply(P["arv"], v[:, :-1])
        + cp.multiply(P["brt"], tau)
        + ch[0:3, :],
        v[:, 1:] == vr,
        z[1:] == cp.multiply(ad[6, :], z[:-1]) + cp.multiply(P["bzs"], sig) + ch[6, :],
    ]
    # thrust cone (eq. 4.19)
    cons.append(cp.SOC(sig, tau, axis=0))
    # slack bounds (eq. 4.16) at the paired node
    zk = z[slack_z_nodes(st)]
    cons += [
        sig + cp.multiply(P["beta1"], zk) >= P["gamma1"],
        sig + cp.multiply(P["beta2"], zk) <= P["gamma2"],
    ]
    if st.mass_bounds:  # eq. 4.20 on nodes 1..N
        cons += [z[1:] <= P["zs_hi"], z[1:] >= P["zs_lo"]]
    if st.dry_mass_floor:
        cons.append(z[-1] >= P["zs_dry"])
    if st.glide_slope and st.n_steps > 1:
        # eq. 4.66 on nodes 1..N-1; node N is the apex (rs_N = 0 by the final condition),
        # where the cone would leave no strictly feasible point
        cons.append(cp.SOC(P["cot_glide"] * r[2, 1:-1], r[0:2, 1:-1], axis=0))
    if st.pointing:  # eq. 4.71
        cons.append(cp.multiply(P["cos_point"], sig) <= cp.sum(cp.multiply(P["axes"], tau), axis=0))
    prob = cp.Problem(cp.Minimize(P["dts"] * cp.sum(sig)), cons)
    if not prob.is_dpp():
        raise AssertionError("generated guidance problem is not DPP")
    return GuidanceProblem(structure=st, problem=prob, params=params, variables=vs)


def unscaled_solution(gp: GuidanceProblem, model: ScaledModel) -> tuple[np.ndarray, np.ndarray]:
    """SI states (N+1, 7) and controls (N, 4) of the current cvxpy solution."""
    v = gp.variables
    xs = np.vstack([v["rs"].value, v["vs"].value, v["zs"].value[None, :]]).T
    us = np.vstack([v["taus"].value, v["sigmas"].value[None, :]]).T
    x = np.empty_like(xs)
    u = np.empty_like(us)
    model.unscale(xs, us, x, u)
    return x, u
