"""Sparse transcription: states and controls are variables, dynamics are equality rows.

Variables (scaled, :mod:`scaling`): ``xs_0..xs_N`` (7 each) then ``us_0..us_N-1`` (4 each).
Rows, in this order:

* A x = b: ``xs_0 = x0s`` (eq. 4.6); ``xs_k+1 - Ahat_k xs_k - Bhat_k us_k = chat_k``
  (eq. 4.32 one step at a time, exact ZOH); ``[rs_N, vs_N] = target`` (eq. 4.7);
* non-negative cone: slack lower/upper bounds (eq. 4.16), mass bounds (eq. 4.20, optional),
  dry-mass floor (optional), thrust pointing (eq. 4.71, optional);
* SOC: thrust ``||taus_k|| <= sigmas_k`` (eq. 4.19, cone 4), glide slope on nodes 1..N-1
  (eq. 4.66, cone 3, optional; node N is the apex, fixed by the final condition).

Cost ``dts * sum sigmas_k`` = delta-v / V (eq. 4.12/4.33). The banded KKT system of this
form is what makes it 10-100x faster than the condensed one (solver-notes).
"""

from __future__ import annotations

import numpy as np

from flightsw.guidance.discretisation import NU, NX
from flightsw.guidance.layout import ConicLayout
from flightsw.guidance.model import B_PATTERN, ScaledModel, a_pattern
from flightsw.guidance.problem import Array, ProblemData, ProblemStructure


class SparseTranscription:
    """Fixed-size sparse conic problem; :meth:`fill` refills it for new data in place."""

    name = "sparse"

    def __init__(self, structure: ProblemStructure) -> None:
        n = structure.n_steps
        self.structure = structure
        self.model = ScaledModel(structure)
        nxv = NX * (n + 1)
        self.n_var = nxv + NU * n
        #: index of state component i at node k: ix[k, i]; control j at k: iu[k, j]
        self.ix = np.arange(nxv).reshape(n + 1, NX)
        self.iu = nxv + np.arange(NU * n).reshape(n, NU)
        L = ConicLayout(self.n_var)
        self.layout = L
        ix, iu = self.ix, self.iu
        # -- equalities ------------------------------------------------------------------
        self.row_x0 = L.eq_rows(NX)
        self.sl_x0 = L.add_eq(self.row_x0, ix[0])
        self.row_dyn = L.eq_rows(NX * n).reshape(n, NX)
        self.sl_dyn_I = L.add_eq(self.row_dyn, ix[1:])
        ar, ac = a_pattern(structure)
        self._ar, self._ac = np.array(ar), np.array(ac)
        self.sl_dyn_A = L.add_eq(self.row_dyn[:, ar], ix[:-1][:, ac])
        br, bc = B_PATTERN
        self._br, self._bc = np.array(br), np.array(bc)
        self.sl_dyn_B = L.add_eq(self.row_dyn[:, br], iu[:, bc])
        self.row_xf = L.eq_rows(6)
        self.sl_xf = L.add_eq(self.row_xf, ix[n, 0:6])
        # -- linear inequalities ---------------------------------------------------------
        m = self.model
        self.row_slo = L.lin_rows(n)
        self.sl_slo_s = L.add_ineq(self.row_slo, iu[m.slack_sigma, 3])
        self.sl_slo_z = L.add_ineq(self.row_slo, ix[m.slack_z, 6])
        self.row_shi = L.lin_rows(n)
        self.sl_shi_s = L.add_ineq(self.row_shi, iu[m.slack_sigma, 3])
        self.sl_shi_z = L.add_ineq(self.row_shi, ix[m.slack_z, 6])
        if structure.mass_bounds:
            self.row_mhi = L.lin_rows(n)
            self.sl_mhi = L.add_ineq(self.row_mhi, ix[1:, 6])
            self.row_mlo = L.lin_rows(n)
            self.sl_mlo = L.add_ineq(self.row_mlo, ix[1:, 6])
        if structure.dry_mass_floor:
            self.row_dry = L.lin_rows(1)
            self.sl_dry = L.add_ineq(self.row_dry, ix[n, 6:7])
        if structure.pointing:
            self.row_pt = L.lin_rows(n)
            self.sl_pt = L.add_ineq(np.repeat(self.row_pt, NU).reshape(n, NU), iu)
        # -- second-order cones ----------------------------------------------------------
        self.row_thrust = L.soc_rows(4, n)
        self.sl_thrust = L.add_ineq(self.row_thrust, iu[:, [3, 0, 1, 2]])
        if structure.glide_slope and n > 1:
            # nodes 1..N-1: at node N, r_N = r_f is the cone's apex (implied by the final
            # condition); keeping that cone would leave no strictly feasible point
            self.row_glide = L.soc_rows(3, n - 1)
            self.sl_glide = L.add_ineq(self.row_glide, ix[1:n][:, [2, 0, 1]])
        self._has_glide = structure.glide_slope and n > 1
        L.freeze()
        self._write_constant_values()
        # flat gather indices of the A_k / B_k structural entries, and a work row of N
        k = np.arange(n)[:, None]
        self._flat_A = (k * NX * NX + self._ar * NX + self._ac).ravel()
        self._flat_B = (k * NX * NU + self._br * NU + self._bc).ravel()
        self._row_dyn_flat = np.ascontiguousarray(self.row_dyn.ravel())
        self._wn = np.zeros(n)

    def _write_constant_values(self) -> None:
        L = self.layout
        L.vals_A[self.sl_x0] = 1.0
        L.vals_A[self.sl_dyn_I] = 1.0
        L.vals_A[self.sl_xf] = 1.0
        L.vals_G[self.sl_slo_s] = -1.0
        L.vals_G[self.sl_shi_s] = 1.0
        if self.structure.mass_bounds:
            L.vals_G[self.sl_mhi] = 1.0
            L.vals_G[self.sl_mlo] = -1.0
        if self.structure.dry_mass_floor:
            L.vals_G[self.sl_dry] = -1.0
        L.vals_G[self.sl_thrust] = -1.0
        if self._has_glide:
            L.vals_G[self.sl_glide] = -1.0
        L.h[self.row_thrust.ravel()] = 0.0

    def fill(self, data: ProblemData) -> None:
        """Refill c, b, h and the CSC values for ``data`` (no allocation of new patterns)."""
        m = self.model
        m.fill(data)
        L, n = self.layout, self.structure.n_steps
        wn = self._wn
        L.c[self.iu[:, 3]] = m.dts
        L.b[self.row_x0] = m.x0s
        # value slices are contiguous views of vals_A / vals_G: gather and negate in place
        va = L.vals_A[self.sl_dyn_A]
        np.take(m.Ahat.reshape(-1), self._flat_A, out=va, mode="clip")
        np.negative(va, out=va)
        vb = L.vals_A[self.sl_dyn_B]
        np.take(m.Bhat.reshape(-1), self._flat_B, out=vb, mode="clip")
        np.negative(vb, out=vb)
        L.b[self._row_dyn_flat] = m.chat.reshape(-1)
        L.b[self.row_xf] = m.xfs
        np.negative(m.beta1, out=L.vals_G[self.sl_slo_z])
        L.h[self.row_slo] = np.negative(m.gamma1, out=wn)
        L.vals_G[self.sl_shi_z] = m.beta2
        L.h[self.row_shi] = m.gamma2
        s = self.structure
        if s.mass_bounds:
            L.h[self.row_mhi] = m.zs_hi
            L.h[self.row_mlo] = np.negative(m.zs_lo, out=wn)
        if s.dry_mass_floor:
            L.h[self.row_dry] = -m.zs_dry
        if s.pointing:
            v = L.vals_G[self.sl_pt].reshape(n, NU)  # a view
            np.negative(m.axes, out=v[:, 0:3])
            v[:, 3] = m.cos_point
            L.h[self.row_pt] = 0.0
        if self._has_glide:
            g = L.vals_G[self.sl_glide].reshape(n - 1, 3)  # a view
            g[:, 0] = -m.cot_glide
        L.commit()

    def extract(self, x: Array, xs_out: Array, us_out: Array) -> None:
        """Scaled states (N+1, 7) and controls (N, 4) from a solution vector of this layout."""
        xs_out[:] = x[self.ix]
        us_out[:] = x[self.iu]
