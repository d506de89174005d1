"""Parameter layout of the generated (cvxpygen) guidance solvers, filled from the flight model.

The generated problem is the *sparse* transcription of :mod:`flightsw.guidance.sparse`
with every number that changes between solves as a parameter. Its parameters are exactly
the scaled per-node quantities of :class:`flightsw.guidance.model.ScaledModel` (same
scaling, :mod:`flightsw.guidance.scaling`: ``r = rf + L rs``, ``v = V vs``,
``z = ln m0 + Z zs``, ``u = (V^2/L) us``), so the generated solve and the hand
transcription see the same scaled problem:

* dynamics ``xs_k+1 = Ahat_k xs_k + Bhat_k us_k + chat_k`` (eqs. 4.26/4.27, 4.77-4.79,
  4.84) with Ahat's structural non-zeros (:func:`flightsw.guidance.model.a_pattern`):
  ``adiag`` (7, N) the diagonal, ``arv`` (3, N) r<-v, ``avr`` (3, N) v<-r (LTV only);
  Bhat's: ``brt`` (3, N) r<-tau, ``bvt`` (3, N) v<-tau, ``bzs`` (N,) z<-sigma;
  ``chat`` (7, N);
* ``x0s`` (7,), ``xfs`` (6,) boundary conditions (eqs. 4.6/4.7), ``dts`` = dt/T the cost
  weight (eq. 4.33);
* slack bounds ``sigmas + beta1 zs >= gamma1``, ``sigmas + beta2 zs <= gamma2`` (eq. 4.16);
  mass bounds ``zs_lo <= zs <= zs_hi`` on nodes 1..N (eq. 4.20); ``zs_dry`` (z_N floor);
  glide slope ``||rs_xy|| <= cot_glide rs_z`` on nodes 1..N-1 (eq. 4.66); pointing
  ``cos_point_k sigmas_k <= axes_k . taus_k`` (eq. 4.71, per-node axis and angle).

Because the discretisation is a parameter, one compiled artefact serves every dt (and
every Taylor order) with the same N and options. Products of two physical parameters
(``mu1 (1 + z1 - ln m0) / ACC`` ...) are already single numbers in the model, which is what
cvxpygen's DPP rules need. Flat buffers are column-major (cvxpygen's order).
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

import numpy as np

from flightsw.guidance.problem import GravityModel, ProblemStructure, SlackNode

Array = np.ndarray

#: Format version of the parameter layout; part of every definition hash.
LAYOUT_VERSION = 3


def structure_dict(st: ProblemStructure) -> dict[str, Any]:
    """Canonical JSON-ready description of what the generated problem depends on.

    ``taylor_order`` is left out: it changes parameter values, not the problem.
    """
    return {
        "n_steps": st.n_steps,
        "gravity": GravityModel(st.gravity).value,
        "glide_slope": bool(st.glide_slope),
        "pointing": bool(st.pointing),
        "mass_bounds": bool(st.mass_bounds),
        "dry_mass_floor": bool(st.dry_mass_floor),
        "slack_node": SlackNode(st.slack_node).value,
        "layout_version": LAYOUT_VERSION,
    }


def structure_from_dict(d: dict[str, Any]) -> ProblemStructure:
    """Inverse of :func:`structure_dict` (manifest read-back)."""
    return ProblemStructure(
        n_steps=int(d["n_steps"]),
        gravity=GravityModel(d["gravity"]),
        glide_slope=bool(d["glide_slope"]),
        pointing=bool(d["pointing"]),
        mass_bounds=bool(d["mass_bounds"]),
        dry_mass_floor=bool(d["dry_mass_floor"]),
        slack_node=SlackNode(d["slack_node"]),
    )


def same_problem(a: ProblemStructure, b: ProblemStructure) -> bool:
    """True when one generated artefact serves both structures."""
    da, db = structure_dict(a), structure_dict(b)
    return da == db


def structure_digest(st: ProblemStructure) -> str:
    """SHA-256 of :func:`structure_dict`."""
    text = json.dumps(structure_dict(st), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def parameter_shapes(st: ProblemStructure) -> dict[str, tuple[int, ...]]:
    """Ordered map parameter name -> shape (valid C names)."""
    n = st.n_steps
    p: dict[str, tuple[int, ...]] = {"x0s": (7,), "xfs": (6,), "dts": ()}
    p["adiag"] = (7, n)
    p["arv"] = (3, n)
    if GravityModel(st.gravity) is GravityModel.LTV:
        p["avr"] = (3, n)
    p["brt"] = (3, n)
    p["bvt"] = (3, n)
    p["bzs"] = (n,)
    p["chat"] = (7, n)
    for name in ("beta1", "gamma1", "beta2", "gamma2"):
        p[name] = (n,)
    if st.mass_bounds:
        p["zs_hi"] = (n,)
        p["zs_lo"] = (n,)
    if st.dry_mass_floor:
        p["zs_dry"] = ()
    if st.glide_slope:
        p["cot_glide"] = ()
    if st.pointing:
        p["axes"] = (3, n)
        p["cos_point"] = (n,)
    return p


def variable_shapes(st: ProblemStructure) -> dict[str, tuple[int, ...]]:
    """Ordered map variable name -> shape (scaled units): rs, vs, zs, taus, sigmas."""
    n = st.n_steps
    return {"rs": (3, n + 1), "vs": (3, n + 1), "zs": (n + 1,), "taus": (3, n), "sigmas": (n,)}


def slack_z_nodes(st: ProblemStructure) -> slice:
    """Nodes of z paired with sigma_0..sigma_N-1 in eq. 4.16 (0..N-1 or 1..N, Table 4.4)."""
    return slice(1, None) if SlackNode(st.slack_node) is SlackNode.END else slice(0, -1)


class ParameterFiller:
    """The flat column-major parameter buffers of one generated problem, allocated once.

    :meth:`fill` copies a :class:`~flightsw.guidance.model.ScaledModel` (already filled
    for the current :class:`~flightsw.guidance.problem.ProblemData`) into the buffers in
    place and returns the names whose values changed since the last fill (only those are
    flagged to the solver).
    """

    def __init__(self, structure: ProblemStructure) -> None:
        self.structure = structure
        self.shapes = parameter_shapes(structure)
        self.buffers: dict[str, Array] = {
            k: np.zeros(int(np.prod(s)) if s else 1) for k, s in self.shapes.items()
        }
        # per-node views (N, rows) of the (rows, N) column-major buffers
        n = structure.n_steps
        self.node_view: dict[str, Array] = {
            k: self.buffers[k].reshape(n, s[0]) for k, s in self.shapes.items() if len(s) == 2
        }
        self._previous = {k: np.full_like(b, np.nan) for k, b in self.buffers.items()}
        self._diff = {k: np.zeros(b.size, dtype=bool) for k, b in self.buffers.items()}
        self._ltv = "avr" in self.shapes
        self.changed: list[str] = []

    def fill(self, model: Any) -> list[str]:
        """Copy the scaled model into the buffers; returns the changed parameter names."""
        b, nv, st = self.buffers, self.node_view, self.structure
        A, B = model.Ahat, model.Bhat
        b["x0s"][:] = model.x0s
        b["xfs"][:] = model.xfs
        b["dts"][0] = model.dts
        np.copyto(nv["adiag"], np.diagonal(A, axis1=1, axis2=2))
        for i in range(3):
            nv["arv"][:, i] = A[:, i, 3 + i]
            if self._ltv:
                nv["avr"][:, i] = A[:, 3 + i, i]
            nv["brt"][:, i] = B[:, i, i]
            nv["bvt"][:, i] = B[:, 3 + i, i]
        b["bzs"][:] = B[:, 6, 3]
        np.copyto(nv["chat"], model.chat)
        b["beta1"][:] = model.beta1
        b["gamma1"][:] = model.gamma1
        b["beta2"][:] = model.beta2
        b["gamma2"][:] = model.gamma2
        if st.mass_bounds:
            b["zs_hi"][:] = model.zs_hi
            b["zs_lo"][:] = model.zs_lo
        if st.dry_mass_floor:
            b["zs_dry"][0] = model.zs_dry
        if st.glide_slope:
            b["cot_glide"][0] = model.cot_glide
        if st.pointing:
            np.copyto(nv["axes"], model.axes)
            b["cos_point"][:] = model.cos_point
        changed = self.changed
        changed.clear()
        for name, buf in b.items():
            prev, diff = self._previous[name], self._diff[name]
            np.not_equal(buf, prev, out=diff)
            if diff.any():
                changed.append(name)
                np.copyto(prev, buf)
        return changed

    def shaped(self, name: str) -> Array:
        """Buffer ``name`` viewed in its parameter shape (column-major)."""
        shape = self.shapes[name]
        buf = self.buffers[name]
        return buf.reshape(shape, order="F") if shape else buf.reshape(())
