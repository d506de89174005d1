"""Parameter layout, scaling and fill rules of the generated (cvxpygen) guidance solvers.

This module is the single place that says what the fixed-size parametrised problem of
``codegen.problems`` looks like from the outside: which Parameters it has (name, shape),
in which non-dimensional units, and how each one is computed from physical inputs. Both
sides use it: ``codegen`` (offline, with cvxpy) builds the problem from
:func:`parameter_shapes`, and the flight backend (no cvxpy) fills the same parameters
through :class:`ParameterFiller` into preallocated flat column-major buffers.

The discrete problem is the sparse transcription of issue 3 (thesis Tables 4.3-4.5 with
the states kept as variables): ZOH controls ``u_k = [tau_k, sigma_k]`` on
``[t_k, t_k+1)``, ``t_k = k dt``; state ``x = [r, v, z = ln m]`` (eq. 4.21);

* dynamics ``r_k+1 = a11 r_k + a12 v_k + b1 (tau_k + g_k)``,
  ``v_k+1 = a21 r_k + a22 v_k + b2 (tau_k + g_k)``, ``z_k+1 = z_k - alpha dt sigma_k``.
  For uniform gravity (eqs. 4.30/4.31) ``a = [1, dt, 0, 1]``, ``b = [dt^2/2, dt]``; for
  the linear time-variant MBP (eqs. 4.77-4.79) ``A_c(r)`` has the block form
  ``kron([[0, 1], [-w^2, 0]], I3)`` with ``w^2 = mu/|r|^3``, so every power of it, the exact
  exponential and every Taylor truncation keep the form ``kron(M_k, I3)``: four scalars
  per node for ``A_d`` and two for ``B_d`` (plus the mass row) describe the discretised
  dynamics exactly, and those six scalars per node are the parameters;
* ``||tau_k|| <= sigma_k`` (eq. 4.19);
* first-order slack bounds ``mu1 (1 - (z - z1)) <= sigma <= mu2 (1 - (z - z2))`` (eq. 4.16)
  at node ``k`` (or ``k+1`` with ``slack_node = "end"``, the thesis's Table 4.4 pairing);
* optional mass bounds ``z2 <= z <= z1`` (eq. 4.20), dry-mass floor ``z_N >= ln m_dry``,
  glide slope ``||r_xy - rf_xy|| <= cot(gamma) (r_z - rf_z)`` on nodes 1..N (eq. 4.66),
  pointing ``n_k . tau_k >= cos(theta_k) sigma_k`` (eq. 4.71, per-node axis for eq. 4.73);
* ``x_0`` fixed, ``r_N, v_N`` fixed; cost ``dt sum sigma_k`` (eq. 4.33, delta-v in m/s).

Scaling (non-dimensional units): length ``L`` [m], time ``T`` [s], so velocity
``V = L/T`` and acceleration ``A = L/T^2``; ``z = z_ref + Z zs`` with ``z_ref = ln m0`` of
the current solve. The cost of the scaled problem is ``delta_v / V``. Products of two
physical parameters are precomputed into one parameter (cvxpygen rejects parameter x
parameter as non-DPP), e.g. ``mu1 (1 + z1 - z_ref) / A``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flightsw.errors import ConfigError

Array = np.ndarray

PHASES = ("standalone", "mbp", "ap")
SLACK_NODES = ("start", "end")
POINTING = ("off", "on")
G0_DEFAULT = 9.80665

#: Format version of the parameter layout; part of every definition hash.
LAYOUT_VERSION = 1


@dataclass(frozen=True)
class Scaling:
    """Non-dimensional units of the generated problem.

    ``length_m`` L [m], ``time_s`` T [s], ``z_unit`` Z [-]: ``r = L rs``, ``v = (L/T) vs``,
    ``tau = (L/T^2) us``, ``z = ln m0 + Z zs``.
    """

    length_m: float
    time_s: float
    z_unit: float = 0.1

    @property
    def velocity_m_s(self) -> float:
        """V = L/T [m/s]."""
        return self.length_m / self.time_s

    @property
    def accel_m_s2(self) -> float:
        """A = L/T^2 [m/s^2]."""
        return self.length_m / self.time_s**2


#: Default units per phase: the Mars case / AP (km, 10 s) and the MBP (1000 km, 600 s).
DEFAULT_SCALING = {
    "standalone": Scaling(length_m=1.0e3, time_s=10.0),
    "ap": Scaling(length_m=1.0e3, time_s=10.0),
    "mbp": Scaling(length_m=1.0e6, time_s=600.0),
}


@dataclass(frozen=True)
class ProblemSpec:
    """Everything that fixes the structure (not the values) of a generated problem.

    ``phase``: ``standalone`` (uniform gravity, thesis Table 4.5 with constant g), ``mbp``
    (inertial LTV dynamics as parameters, no glide slope) or ``ap`` (landing-site frame,
    per-node gravity vector, glide slope and per-node pointing as parameters).
    ``n_steps`` N and ``dt_s`` [s] (t_f = N dt). Options switch constraint groups on; their
    values are parameters.
    """

    phase: str
    n_steps: int
    dt_s: float
    glide_slope: bool = False
    pointing: bool = False
    mass_bounds: bool = False
    dry_mass: bool = False
    slack_node: str = "start"
    scaling: Scaling = field(default_factory=lambda: DEFAULT_SCALING["standalone"])

    def __post_init__(self) -> None:
        if self.phase not in PHASES:
            raise ConfigError(f"{self.phase!r} is not allowed; one of {PHASES}", key="phase")
        if not (isinstance(self.n_steps, int) and 2 <= self.n_steps <= 20000):
            raise ConfigError(f"{self.n_steps!r} is out of range; allowed [2, 20000]", key="N")
        if not (math.isfinite(self.dt_s) and 0.0 < self.dt_s <= 100.0):
            raise ConfigError(f"{self.dt_s!r} is out of range; allowed (0, 100] s", key="dt")
        if self.slack_node not in SLACK_NODES:
            raise ConfigError(
                f"{self.slack_node!r} is not allowed; one of {SLACK_NODES}", key="slack_node"
            )
        if self.phase == "mbp" and self.glide_slope:
            raise ConfigError(
                "the MBP is solved in the inertial frame: no glide slope (thesis 4.2.3)",
                key="glide_slope",
            )
        s = self.scaling
        for name in ("length_m", "time_s", "z_unit"):
            v = getattr(s, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ConfigError(f"{v!r} is out of range; allowed (0, inf)", key=f"scaling.{name}")

    @property
    def h(self) -> float:
        """Non-dimensional step dt/T."""
        return self.dt_s / self.scaling.time_s

    @property
    def ltv(self) -> bool:
        """True when the discretised dynamics are per-node parameters (MBP)."""
        return self.phase == "mbp"

    @property
    def gravity(self) -> str:
        """How gravity enters: ``uniform`` (one g), ``per_node`` (g_k, AP), ``in_a`` (MBP)."""
        return {"standalone": "uniform", "ap": "per_node", "mbp": "in_a"}[self.phase]

    def to_dict(self) -> dict[str, Any]:
        """Canonical JSON-ready dict (for the manifest and the hash)."""
        d = dataclasses.asdict(self)
        d["layout_version"] = LAYOUT_VERSION
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> ProblemSpec:
        """Inverse of :meth:`to_dict` (manifest read-back)."""
        d = dict(d)
        d.pop("layout_version", None)
        d["scaling"] = Scaling(**d["scaling"])
        return cls(**d)

    def digest(self) -> str:
        """SHA-256 of the canonical spec (the structural part of the definition hash)."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


def parameter_shapes(spec: ProblemSpec) -> dict[str, tuple[int, ...]]:
    """Ordered map parameter name -> shape (C-valid names; flat buffers are column-major)."""
    n = spec.n_steps
    p: dict[str, tuple[int, ...]] = {"x0": (7,), "xf": (6,), "zrate": ()}
    if spec.ltv:
        p["ad"] = (4, n)
        p["bd"] = (2, n)
    if spec.gravity == "uniform":
        p["grav"] = (3,)
    elif spec.gravity == "per_node":
        p["grav"] = (3, n)
    p["lo_z"] = (n,)
    p["lo_b"] = (n,)
    p["hi_z"] = (n,)
    p["hi_b"] = (n,)
    if spec.mass_bounds:
        p["zmin"] = (n,)
        p["zmax"] = (n,)
    if spec.dry_mass:
        p["zdry"] = ()
    if spec.glide_slope:
        p["gs_cot"] = ()
        p["gs_off"] = ()
    if spec.pointing:
        p["pn"] = (3, n)
        p["pc"] = (n,)
    return p


VARIABLE_SHAPES = ("r", "v", "z", "tau", "sigma")


def variable_shapes(spec: ProblemSpec) -> dict[str, tuple[int, ...]]:
    """Ordered map variable name -> shape (scaled units)."""
    n = spec.n_steps
    return {"r": (3, n + 1), "v": (3, n + 1), "z": (n + 1,), "tau": (3, n), "sigma": (n,)}


def slack_times(spec: ProblemSpec) -> Array:
    """Times t [s] at which the slack/mass bounds of sigma_k are evaluated (N,)."""
    k = np.arange(spec.n_steps, dtype=float)
    if spec.slack_node == "end":
        k = k + 1.0
    return k * spec.dt_s


@dataclass
class PhysicalInputs:
    """Physical inputs of one solve (SI units, frame of the phase).

    ``r0_m, v0_m_s`` initial state, ``m0_kg`` initial mass, ``rf_m, vf_m_s`` target,
    ``thrust_min_N, thrust_max_N`` guidance thrust bounds, ``isp_s``, ``g0_m_s2``.
    Phase-specific: ``g_m_s2`` (3,) uniform gravity (standalone) or (N, 3) per node (AP);
    ``ad, bd`` (N, 4)/(N, 2) per-node discretised dynamics scalars in SI (MBP, see
    :func:`ltv_coefficients`); ``dry_mass_kg``; ``glide_slope_deg`` (angle above the
    horizon); ``pointing_axis`` (N, 3) unit vectors and ``pointing_max_deg`` (scalar or (N,)).
    """

    r0_m: Array
    v0_m_s: Array
    m0_kg: float
    rf_m: Array
    vf_m_s: Array
    thrust_min_N: float
    thrust_max_N: float
    isp_s: float
    g0_m_s2: float = G0_DEFAULT
    g_m_s2: Array | None = None
    ad: Array | None = None
    bd: Array | None = None
    dry_mass_kg: float | None = None
    glide_slope_deg: float | None = None
    pointing_axis: Array | None = None
    pointing_max_deg: float | Array | None = None


def ltv_coefficients(
    r_nominal_m: Array, mu_m3_s2: float, dt_s: float, *, taylor_order: int | None = None
) -> tuple[Array, Array]:
    """Per-node scalars of A_d, B_d for the LTV point-mass system (thesis eqs. 4.77-4.79).

    ``A_c(r_k) = kron([[0, 1], [-w_k^2, 0]], I3)`` (r, v part) with ``w_k^2 = mu/|r_k|^3``.
    Returns ``ad`` (N, 4) = [a11, a12, a21, a22] (units 1, s, 1/s^2... SI) and ``bd``
    (N, 2) = [b1 (s^2), b2 (s)] so that ``r' = a11 r + a12 v + b1 tau``,
    ``v' = a21 r + a22 v + b2 tau``. ``taylor_order=None`` is the exact exponential
    (harmonic oscillator); an integer is the truncated series of eqs. 4.78/4.79.
    """
    r = np.asarray(r_nominal_m, dtype=float)
    w2 = mu_m3_s2 / np.linalg.norm(r, axis=1) ** 3
    n = r.shape[0]
    ad = np.empty((n, 4))
    bd = np.empty((n, 2))
    if taylor_order is None:
        w = np.sqrt(w2)
        c, s = np.cos(w * dt_s), np.sin(w * dt_s)
        ad[:, 0] = c
        ad[:, 1] = s / w
        ad[:, 2] = -w * s
        ad[:, 3] = c
        bd[:, 0] = (1.0 - c) / w2
        bd[:, 1] = s / w
        return ad, bd
    for k in range(n):
        M = np.array([[0.0, 1.0], [-w2[k], 0.0]])
        Ad = np.eye(2)
        Bd = np.zeros(2)
        term = np.eye(2)
        for j in range(1, taylor_order + 1):
            # A^j dt^j / j! and A^(j-1) B dt^j / j!, B = [0, 1]
            Bd = Bd + term @ np.array([0.0, 1.0]) * dt_s**j / math.factorial(j)
            term = term @ M
            Ad = Ad + term * dt_s**j / math.factorial(j)
        ad[k] = Ad.ravel()
        bd[k] = Bd
    return ad, bd


class ParameterFiller:
    """Fills the flat column-major parameter buffers of one generated problem.

    All buffers are allocated once in ``__init__`` (``self.buffers[name]``, float64,
    Fortran order flattened); :meth:`fill` writes physical inputs into them in place and
    returns the names whose values changed (so only those are flagged to the solver).
    Bad inputs raise :class:`~flightsw.errors.ConfigError` naming the key and range.
    """

    def __init__(self, spec: ProblemSpec) -> None:
        self.spec = spec
        self.shapes = parameter_shapes(spec)
        self.buffers: dict[str, Array] = {
            name: np.zeros(int(np.prod(shape)) if shape else 1) for name, shape in self.shapes.items()
        }
        self._previous = {name: np.full_like(b, np.nan) for name, b in self.buffers.items()}
        self._t = slack_times(spec)
        n = spec.n_steps
        self._z1 = np.empty(n)
        self._z2 = np.empty(n)
        self._mu1 = np.empty(n)
        self._mu2 = np.empty(n)
        self.z_ref = 0.0

    # -- checks -------------------------------------------------------------------------
    @staticmethod
    def _vec(x: Any, shape: tuple[int, ...], key: str) -> Array:
        a = np.asarray(x, dtype=float)
        if a.shape != shape:
            raise ConfigError(f"expected shape {shape}, got {a.shape}", key=key)
        if not np.all(np.isfinite(a)):
            raise ConfigError("must be finite", key=key)
        return a

    @staticmethod
    def _pos(x: float, key: str, hi: float = math.inf) -> float:
        if not (isinstance(x, int | float) and math.isfinite(x) and 0.0 < x <= hi):
            raise ConfigError(f"{x!r} is out of range; allowed (0, {hi:g}]", key=key)
        return float(x)

    def fill(self, inp: PhysicalInputs) -> list[str]:
        """Write ``inp`` (SI) into the scaled buffers; return the names that changed."""
        sp, sc, n = self.spec, self.spec.scaling, self.spec.n_steps
        L, V, A, Z = sc.length_m, sc.velocity_m_s, sc.accel_m_s2, sc.z_unit
        m0 = self._pos(inp.m0_kg, "m0")
        tmin = self._pos(inp.thrust_min_N, "thrust_min")
        tmax = self._pos(inp.thrust_max_N, "thrust_max")
        if tmin > tmax:
            raise ConfigError(f"{tmin:g} exceeds thrust_max {tmax:g} N", key="thrust_min")
        isp = self._pos(inp.isp_s, "isp")
        g0 = self._pos(inp.g0_m_s2, "g0")
        alpha = 1.0 / (g0 * isp)
        t_end = float(self._t[-1])
        if m0 - alpha * tmax * t_end <= 0.0:
            raise ConfigError(
                f"m0 - alpha*thrust_max*t = {m0 - alpha * tmax * t_end:g} kg <= 0 at t = "
                f"{t_end:g} s (eq. 4.18b); allowed > 0",
                key="thrust_max",
            )
        self.z_ref = z_ref = math.log(m0)
        b = self.buffers
        r0 = self._vec(inp.r0_m, (3,), "r0")
        v0 = self._vec(inp.v0_m_s, (3,), "v0")
        rf = self._vec(inp.rf_m, (3,), "rf")
        vf = self._vec(inp.vf_m_s, (3,), "vf")
        b["x0"][0:3] = r0 / L
        b["x0"][3:6] = v0 / V
        b["x0"][6] = 0.0  # z0 = z_ref
        b["xf"][0:3] = rf / L
        b["xf"][3:6] = vf / V
        b["zrate"][0] = alpha * sp.dt_s * A / Z
        if sp.ltv:
            if inp.ad is None or inp.bd is None:
                raise ConfigError("the MBP needs per-node dynamics ad (N, 4), bd (N, 2)", key="ad")
            ad = self._vec(inp.ad, (n, 4), "ad")
            bd = self._vec(inp.bd, (n, 2), "bd")
            T = sc.time_s
            # rows of the (4, N) parameter, column-major flat: index 4*k + i
            scale_a = np.array([1.0, 1.0 / T, T, 1.0])
            scale_b = np.array([1.0 / T**2, 1.0 / T])
            b["ad"].reshape(n, 4)[:] = ad * scale_a
            b["bd"].reshape(n, 2)[:] = bd * scale_b
        if sp.gravity == "uniform":
            if inp.g_m_s2 is None:
                raise ConfigError("missing gravity vector", key="g")
            b["grav"][:] = self._vec(inp.g_m_s2, (3,), "g") / A
        elif sp.gravity == "per_node":
            if inp.g_m_s2 is None:
                raise ConfigError("missing per-node gravity (N, 3)", key="g")
            b["grav"].reshape(n, 3)[:] = self._vec(inp.g_m_s2, (n, 3), "g") / A
        # first-order slack bounds, eqs. 4.16-4.18
        t = self._t
        np.log(m0 - alpha * tmin * t, out=self._z1)
        np.log(m0 - alpha * tmax * t, out=self._z2)
        np.exp(-self._z1, out=self._mu1)
        self._mu1 *= tmin
        np.exp(-self._z2, out=self._mu2)
        self._mu2 *= tmax
        np.multiply(self._mu1, Z / A, out=b["lo_z"])
        np.multiply(self._mu1, (1.0 + self._z1 - z_ref) / A, out=b["lo_b"])
        np.multiply(self._mu2, Z / A, out=b["hi_z"])
        np.multiply(self._mu2, (1.0 + self._z2 - z_ref) / A, out=b["hi_b"])
        if sp.mass_bounds:
            np.divide(self._z2 - z_ref, Z, out=b["zmin"])
            np.divide(self._z1 - z_ref, Z, out=b["zmax"])
        if sp.dry_mass:
            if inp.dry_mass_kg is None:
                raise ConfigError("missing dry mass", key="dry_mass")
            md = self._pos(inp.dry_mass_kg, "dry_mass", hi=m0)
            b["zdry"][0] = (math.log(md) - z_ref) / Z
        if sp.glide_slope:
            if inp.glide_slope_deg is None:
                raise ConfigError("missing glide slope angle", key="glide_slope_deg")
            gs = inp.glide_slope_deg
            if not (isinstance(gs, int | float) and 0.0 < gs < 90.0):
                raise ConfigError(f"{gs!r} is out of range; allowed (0, 90) deg", key="glide_slope_deg")
            cot = 1.0 / math.tan(math.radians(gs))
            b["gs_cot"][0] = cot
            b["gs_off"][0] = cot * rf[2] / L
        if sp.pointing:
            if inp.pointing_max_deg is None:
                raise ConfigError("missing pointing margin", key="pointing_max_deg")
            th = np.broadcast_to(np.asarray(inp.pointing_max_deg, dtype=float), (n,))
            if not np.all((th > 0.0) & (th <= 180.0)):
                raise ConfigError("out of range; allowed (0, 180] deg", key="pointing_max_deg")
            axis = (
                np.broadcast_to(np.array([0.0, 0.0, 1.0]), (n, 3))
                if inp.pointing_axis is None
                else self._vec(inp.pointing_axis, (n, 3), "pointing_axis")
            )
            norms = np.linalg.norm(axis, axis=1)
            if not np.all(np.abs(norms - 1.0) < 1e-6):
                raise ConfigError("axes must be unit vectors", key="pointing_axis")
            b["pn"].reshape(n, 3)[:] = axis
            np.cos(np.radians(th), out=b["pc"])
        changed = []
        for name, buf in b.items():
            prev = self._previous[name]
            if not np.array_equal(buf, prev):
                changed.append(name)
                prev[:] = buf
        return changed

    def shaped(self, name: str) -> Array:
        """View of buffer ``name`` in its parameter shape (column-major)."""
        shape = self.shapes[name]
        buf = self.buffers[name]
        return buf.reshape(shape, order="F") if shape else buf.reshape(())
