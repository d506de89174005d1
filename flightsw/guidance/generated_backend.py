"""Flight backends ``generated-ecos`` / ``generated-qoco``: the cvxpygen C solvers.

The compiled artefact (a directory ``cpg_<solver>_<hash>/`` with ``manifest.json`` and
the pybind11 module ``cpg_module``) is produced offline by ``codegen`` and loaded here by
name with :mod:`importlib`; this module never imports cvxpy or codegen.

Memory (thesis practical note 4.3 and design.md "fixed memory"): every buffer is
allocated in ``__init__``: the flat column-major parameter buffers
(:class:`~flightsw.guidance.generated_layout.ParameterFiller`), the solution arrays,
the check work arrays and the module's ``cpg_params``/``cpg_updated`` objects. The first
(setup) solve runs in ``__init__`` too: generated ECOS calls ``ECOS_setup`` there, which
is the only place the C side allocates (the KKT matrix, its AMD ordering and LDL factor,
the cone and iterate vectors: ``preproc.c``/``splamm.c``); later solves go through
``ECOS_updateData``/``ecos_updateDataEntry_h`` and ``ECOS_solve``, which do not allocate.
Generated QOCO likewise allocates in ``qoco_setup`` on the first solve only. What still
allocates per solve is the pybind11 wrapper of the Python extension (it converts the
parameter vectors and returns the result as Python lists); a C flight build calls
``cpg_solve()`` directly on the static ``CPG_Params``/``CPG_Prim`` structs and has none.
"""

from __future__ import annotations

import importlib
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from flightsw.errors import ConfigError
from flightsw.guidance.generated_layout import (
    ParameterFiller,
    PhysicalInputs,
    ProblemSpec,
    variable_shapes,
)
from flightsw.guidance.generated_status import SolveStatus, map_status

Array = np.ndarray
BACKENDS = {"generated-ecos": "ecos", "generated-qoco": "qoco", "generated-qocogen": "qocogen"}

#: Independent-check tolerance on scaled residuals (1e-5 of a unit: 1 cm for L = 1 km).
CHECK_TOL = 1e-5


def load_module(artifact_dir: str | Path) -> tuple[ModuleType, dict[str, Any]]:
    """Import ``<artifact_dir>/cpg_module`` by package name; returns (module, manifest)."""
    d = Path(artifact_dir).resolve()
    mpath = d / "manifest.json"
    if not mpath.is_file():
        raise ConfigError(f"no manifest.json in {d}: build it with `pinpoint codegen build`",
                          key="artifact")
    manifest = json.loads(mpath.read_text())
    name = manifest["module"]
    if d.name != name:
        raise ConfigError(f"directory name {d.name!r} differs from manifest module {name!r}",
                          key="artifact")
    parent = str(d.parent)
    added = parent not in sys.path
    if added:
        sys.path.insert(0, parent)
    try:
        module = importlib.import_module(f"{name}.cpg_module")
    finally:
        if added:
            sys.path.remove(parent)
    return module, manifest


@dataclass
class GeneratedSolution:
    """Result of one generated solve, physical units, arrays preallocated and reused.

    ``r_m`` (N+1, 3) [m], ``v_m_s`` (N+1, 3) [m/s], ``mass_kg`` (N+1), ``thrust_N``
    (N, 3) [N] = m(t_k) tau_k, ``sigma`` (N) [m/s^2], ``delta_v_m_s`` the cost dt sum sigma
    (eq. 4.33), ``fuel_kg`` = m0 - m_N, ``solve_time_s`` wall time of the C call,
    ``check_violation`` the largest scaled residual found by the independent check.
    """

    n_steps: int
    status: SolveStatus = SolveStatus.NUMERIC
    solver_status: int = 0
    iterations: int = 0
    delta_v_m_s: float = math.nan
    fuel_kg: float = math.nan
    final_mass_kg: float = math.nan
    solve_time_s: float = 0.0
    check_violation: float = math.nan
    r_m: Array = field(init=False)
    v_m_s: Array = field(init=False)
    mass_kg: Array = field(init=False)
    thrust_N: Array = field(init=False)
    sigma: Array = field(init=False)

    def __post_init__(self) -> None:
        n = self.n_steps
        self.r_m = np.zeros((n + 1, 3))
        self.v_m_s = np.zeros((n + 1, 3))
        self.mass_kg = np.zeros(n + 1)
        self.thrust_N = np.zeros((n, 3))
        self.sigma = np.zeros(n)


class GeneratedBackend:
    """One loaded generated solver with fixed buffers; :meth:`solve` per guidance pass.

    ``artifact_dir``: the artefact directory (``codegen.build.build(...).directory``).
    ``setup_inputs``: physical inputs of the setup solve done here (so the solver's
    workspace is allocated before flight). ``settings``: solver settings by cvxpygen name
    (e.g. ``{"maxit": 100}`` for ECOS, ``{"max_iters": 100}`` for QOCO).
    """

    def __init__(
        self,
        artifact_dir: str | Path,
        setup_inputs: PhysicalInputs,
        *,
        settings: dict[str, float] | None = None,
        check_tol: float = CHECK_TOL,
    ) -> None:
        self.module, self.manifest = load_module(artifact_dir)
        self.solver: str = self.manifest["solver"]
        if self.solver not in ("ecos", "qoco", "qocogen"):
            raise ConfigError(f"{self.solver!r} artefacts cannot be loaded; allowed ecos, qoco, "
                              "qocogen", key="solver")
        self.name = f"generated-{self.solver}"
        self.spec = ProblemSpec.from_dict(self.manifest["spec"])
        self.filler = ParameterFiller(self.spec)
        self.check_tol = float(check_tol)
        m = self.module
        # QOCOGEN returns status 4 with 0 iterations unless defaults are set first.
        m.set_solver_default_settings()
        for key, value in (settings or {}).items():
            setter = getattr(m, f"set_solver_{key}", None)
            if setter is None:
                raise ConfigError(f"unknown {self.solver} setting", key=f"settings.{key}")
            setter(value)
        self._params = m.cpg_params()
        self._updated = m.cpg_updated()
        self._names = list(self.filler.shapes)
        self._scalar = {n: self.filler.shapes[n] == () for n in self._names}
        n = self.spec.n_steps
        shapes = variable_shapes(self.spec)
        self._flat = {k: np.zeros(int(np.prod(s))) for k, s in shapes.items()}
        self._var = {k: self._flat[k].reshape(s, order="F") for k, s in shapes.items()}
        self._w3 = np.zeros((3, n))
        self._w1 = np.zeros(n)
        self.solution = GeneratedSolution(n_steps=n)
        self.setup_time_s = 0.0
        t0 = time.perf_counter()
        self.solve(setup_inputs)
        self.setup_time_s = time.perf_counter() - t0

    # ------------------------------------------------------------------------------------
    def solve(self, inputs: PhysicalInputs) -> GeneratedSolution:
        """Fill the parameters from ``inputs`` (SI), solve, map the status, check.

        Bad inputs give status INPUT_REJECTED (no solver call). A solution whose
        independent check fails is reported NUMERIC, never OK.
        """
        sol = self.solution
        try:
            changed = self.filler.fill(inputs)
        except ConfigError:
            sol.status = SolveStatus.INPUT_REJECTED
            sol.solver_status = 0
            sol.iterations = 0
            return sol
        par, upd, buf = self._params, self._updated, self.filler.buffers
        for name in self._names:
            flag = name in changed
            if flag:
                setattr(par, name, float(buf[name][0]) if self._scalar[name] else buf[name])
            setattr(upd, name, flag)
        t0 = time.perf_counter()
        res = self.module.solve(upd, par)
        sol.solve_time_s = time.perf_counter() - t0
        info = res.cpg_info
        sol.solver_status = int(info.status)
        sol.iterations = int(info.iter)
        status = map_status(self.solver, sol.solver_status, float(info.pri_res))
        prim = res.cpg_prim
        for k, flat in self._flat.items():
            flat[:] = getattr(prim, k)
        if status in (SolveStatus.OK, SolveStatus.OK_INACCURATE):
            sol.check_violation = self.check()
            if not (sol.check_violation <= self.check_tol):
                status = SolveStatus.NUMERIC
        else:
            sol.check_violation = math.nan
        sol.status = status
        self._to_physical(float(info.obj_val))
        return sol

    # ------------------------------------------------------------------------------------
    def check(self) -> float:
        """Independent solution check: largest scaled violation of every constraint.

        Recomputes from the returned variables and the parameter buffers (not from the
        solver's residuals): finite values, x_0 and (r_N, v_N), the dynamics rows, the
        thrust cone (eq. 4.19), slack bounds (4.16), mass bounds (4.20), dry mass, glide
        slope (4.66) and pointing (4.71). Returns inf for non-finite values.
        """
        sp, f, v = self.spec, self.filler, self._var
        for a in self._flat.values():
            if not np.all(np.isfinite(a)):
                return math.inf
        r, vel, z, tau, sig = v["r"], v["v"], v["z"], v["tau"], v["sigma"]
        x0, xf = f.buffers["x0"], f.buffers["xf"]
        worst = max(
            float(np.max(np.abs(r[:, 0] - x0[0:3]))),
            float(np.max(np.abs(vel[:, 0] - x0[3:6]))),
            abs(float(z[0] - x0[6])),
            float(np.max(np.abs(r[:, -1] - xf[0:3]))),
            float(np.max(np.abs(vel[:, -1] - xf[3:6]))),
        )
        w3, w1 = self._w3, self._w1
        # acceleration tau + g in w3
        np.copyto(w3, tau)
        if sp.gravity == "uniform":
            w3 += f.shaped("grav")[:, None]
        elif sp.gravity == "per_node":
            w3 += f.shaped("grav")
        h = sp.h
        if sp.ltv:
            ad, bd = f.shaped("ad"), f.shaped("bd")
            pred_r = ad[0] * r[:, :-1] + ad[1] * vel[:, :-1] + bd[0] * w3
            pred_v = ad[2] * r[:, :-1] + ad[3] * vel[:, :-1] + bd[1] * w3
        else:
            pred_r = r[:, :-1] + h * vel[:, :-1] + (0.5 * h * h) * w3
            pred_v = vel[:, :-1] + h * w3
        worst = max(worst, float(np.max(np.abs(r[:, 1:] - pred_r))),
                    float(np.max(np.abs(vel[:, 1:] - pred_v))))
        zrate = float(f.buffers["zrate"][0])
        np.multiply(sig, zrate, out=w1)
        worst = max(worst, float(np.max(np.abs(z[1:] - (z[:-1] - w1)))))
        # thrust cone ||tau|| <= sigma
        np.subtract(np.linalg.norm(tau, axis=0), sig, out=w1)
        worst = max(worst, float(np.max(w1)))
        zk = z[1:] if sp.slack_node == "end" else z[:-1]
        lo = f.buffers["lo_b"] - sig - f.buffers["lo_z"] * zk
        hi = sig + f.buffers["hi_z"] * zk - f.buffers["hi_b"]
        worst = max(worst, float(np.max(lo)), float(np.max(hi)))
        if sp.mass_bounds:
            worst = max(worst, float(np.max(f.buffers["zmin"] - zk)),
                        float(np.max(zk - f.buffers["zmax"])))
        if sp.dry_mass:
            worst = max(worst, float(f.buffers["zdry"][0] - z[-1]))
        if sp.glide_slope:
            cot, off = float(f.buffers["gs_cot"][0]), float(f.buffers["gs_off"][0])
            dxy = r[0:2, 1:] - xf[0:2, None]
            gs = np.hypot(dxy[0], dxy[1]) - (cot * r[2, 1:] - off)
            worst = max(worst, float(np.max(gs)))
        if sp.pointing:
            pn, pc = f.shaped("pn"), f.buffers["pc"]
            pt = pc * sig - np.sum(pn * tau, axis=0)
            worst = max(worst, float(np.max(pt)))
        return worst

    def _to_physical(self, obj_scaled: float) -> None:
        sc, f, v, sol = self.spec.scaling, self.filler, self._var, self.solution
        L, V, A, Z = sc.length_m, sc.velocity_m_s, sc.accel_m_s2, sc.z_unit
        np.multiply(v["r"].T, L, out=sol.r_m)
        np.multiply(v["v"].T, V, out=sol.v_m_s)
        np.multiply(v["z"], Z, out=sol.mass_kg)
        sol.mass_kg += f.z_ref
        np.exp(sol.mass_kg, out=sol.mass_kg)
        np.multiply(v["tau"].T, A, out=sol.thrust_N)
        sol.thrust_N *= sol.mass_kg[:-1, None]
        np.multiply(v["sigma"], A, out=sol.sigma)
        sol.delta_v_m_s = obj_scaled * V
        sol.final_mass_kg = float(sol.mass_kg[-1])
        sol.fuel_kg = float(sol.mass_kg[0] - sol.mass_kg[-1])

    def to_json(self) -> dict[str, Any]:
        """The JSON contract of ``pinpoint guidance solve --json`` (issue 3) for this solve."""
        s, n = self.solution, self.spec.n_steps
        return {
            "status": s.status.value if hasattr(s.status, "value") else str(s.status),
            "solver": self.name,
            "fuel_kg": s.fuel_kg,
            "final_mass_kg": s.final_mass_kg,
            "delta_v_m_s": s.delta_v_m_s,
            "solve_time_s": s.solve_time_s,
            "solver_iterations": s.iterations,
            "passes": 1,
            "t_s": [k * self.spec.dt_s for k in range(n + 1)],
            "r_m": s.r_m.tolist(),
            "v_m_s": s.v_m_s.tolist(),
            "mass_kg": s.mass_kg.tolist(),
            "thrust_N": s.thrust_N.tolist(),
            "sigma": s.sigma.tolist(),
        }
