"""The discrete guidance problem: structure (fixed at build) and data (refilled per solve).

Thesis ch. 4 (Tables 4.4, 4.5, 4.8, Appendix B). State x = [r, v, z = ln m] (eq. 4.21),
control u = [tau, sigma] (eq. 4.22) held constant (ZOH) on [t_k, t_k+1), t_k = k dt,
k = 0..N-1, N = tf/dt. Every quantity is SI and expressed in the problem's frame
(``frame``: "I" inertial for the MBP, "L" landing site for the AP, "P" for a standalone
problem with z up).

:class:`ProblemStructure` fixes what the conic layout depends on (N, which constraints
exist, the gravity model); :class:`ProblemData` holds the numbers that a solve refills
(boundary states, engine, per-node gravity or LTV nominal, pointing axes, angles).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

from flightsw.errors import ConfigError

Array = NDArray[np.float64]

#: Nodes above this are refused (memory of the fixed layout, and Table 6.1's range).
MAX_STEPS = 20000


class GravityModel(StrEnum):
    """How gravity enters the dynamics (4.1.3, 4.2.3)."""

    #: constant vector g (eq. 4.23), linear time-invariant
    UNIFORM = "uniform"
    #: time-variant gravity vector g(r_k) at each node (eq. 4.84), same A_d, B_d
    TIME_VARIANT = "time_variant"
    #: linear time-variant system A_c(r_k) = [[0, I], [-mu/|r_k|^3 I, 0]] (eq. 4.77)
    LTV = "ltv"


class SlackNode(StrEnum):
    """Which node's mass the slack bounds of sigma_k use (eq. 4.16)."""

    #: sigma_k with z_k and z1, z2, mu1, mu2 at t_k (k = 0..N-1), the issue's default
    START = "start"
    #: sigma_(k-1) with z_k at t_k (k = 1..N): the thesis's Table 4.4 pairing
    END = "end"


@dataclass(frozen=True)
class ProblemStructure:
    """What the conic layout depends on; fixed when a layout is built.

    ``n_steps`` N (controls u_0..u_N-1, states x_0..x_N); ``gravity`` the model;
    ``glide_slope`` adds eq. 4.66 on nodes 1..N; ``pointing`` adds eq. 4.71 on controls
    0..N-1; ``mass_bounds`` adds eq. 4.20 on nodes 1..N; ``dry_mass_floor`` adds
    z_N >= ln m_dry; ``slack_node`` selects the pairing of eq. 4.16;
    ``taylor_order`` None = exact matrix exponential, else eqs. 4.78/4.79 truncated after
    dt^order (Table 4.6).
    """

    n_steps: int
    gravity: GravityModel = GravityModel.UNIFORM
    glide_slope: bool = False
    pointing: bool = False
    mass_bounds: bool = False
    dry_mass_floor: bool = False
    slack_node: SlackNode = SlackNode.START
    taylor_order: int | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.n_steps, int) and 1 <= self.n_steps <= MAX_STEPS):
            raise ConfigError(f"N = {self.n_steps!r}; allowed integer in [1, {MAX_STEPS}]", key="N")
        if self.taylor_order is not None and not (1 <= self.taylor_order <= 12):
            raise ConfigError(
                f"{self.taylor_order!r}; allowed [1, 12] or exact", key="taylor_order"
            )
        object.__setattr__(self, "gravity", GravityModel(self.gravity))
        object.__setattr__(self, "slack_node", SlackNode(self.slack_node))


@dataclass
class ProblemData:
    """Numbers of one solve (SI, problem frame). Arrays are allocated once, refilled in place.

    Attributes
    ----------
    dt_s: node spacing [s]; ``tf_s = N dt``.
    r0_m, v0_m_s, m0_kg: initial position [m], velocity [m/s], mass [kg] (eq. 4.6).
    rf_m, vf_m_s: final position [m] and velocity [m/s] (eq. 4.7).
    thrust_min_N, thrust_max_N: T_l, T_h for guidance (eq. 4.5) [N].
    isp_s, g0_m_s2: specific impulse [s] and standard gravity [m/s^2] (eq. 4.4).
    g_m_s2: (N, 3) gravity at each node t_k [m/s^2] (uniform: all rows equal; eq. 4.84).
    mu_m3_s2: gravitational parameter for the LTV system (eq. 4.75) [m^3/s^2].
    r_nominal_m: (N, 3) nominal positions at t_k for A_c(r_k) (eq. 4.77) [m].
    glide_slope_rad: alpha above the horizon (eq. 4.66), cone apex at ``rf_m``.
    pointing_axes: (N, 3) unit axes n_k (eq. 4.71/4.73), one per control.
    pointing_max_rad: theta (eq. 4.71).
    dry_mass_kg: floor on the final mass (z_N >= ln m_dry).
    """

    structure: ProblemStructure
    dt_s: float
    r0_m: Array
    v0_m_s: Array
    m0_kg: float
    rf_m: Array
    vf_m_s: Array
    thrust_min_N: float
    thrust_max_N: float
    isp_s: float
    g0_m_s2: float
    g_m_s2: Array = field(default=None)  # type: ignore[assignment]
    mu_m3_s2: float = 0.0
    r_nominal_m: Array = field(default=None)  # type: ignore[assignment]
    glide_slope_rad: float = 0.0
    pointing_axes: Array = field(default=None)  # type: ignore[assignment]
    pointing_max_rad: float = math.pi
    dry_mass_kg: float = 0.0
    frame: str = "P"

    def __post_init__(self) -> None:
        n = self.structure.n_steps
        self.r0_m = np.array(self.r0_m, dtype=float).reshape(3)
        self.v0_m_s = np.array(self.v0_m_s, dtype=float).reshape(3)
        self.rf_m = np.array(self.rf_m, dtype=float).reshape(3)
        self.vf_m_s = np.array(self.vf_m_s, dtype=float).reshape(3)
        self.g_m_s2 = _per_node(self.g_m_s2, n, (0.0, 0.0, 0.0))
        self.r_nominal_m = _per_node(self.r_nominal_m, n, self.r0_m)
        self.pointing_axes = _per_node(self.pointing_axes, n, (0.0, 0.0, 1.0))

    @property
    def n_steps(self) -> int:
        return self.structure.n_steps

    @property
    def tf_s(self) -> float:
        """Time of flight N dt [s]."""
        return self.structure.n_steps * self.dt_s

    @property
    def alpha_s_m(self) -> float:
        """a = 1/(g0 Isp) (eq. 4.4) [s/m]."""
        return 1.0 / (self.g0_m_s2 * self.isp_s)

    @property
    def z0(self) -> float:
        """ln m0 (eq. 4.13)."""
        return math.log(self.m0_kg)

    def t_nodes_s(self, out: Array | None = None) -> Array:
        """Node times t_k = k dt, k = 0..N [s] (integer multiples, never accumulated)."""
        n = self.structure.n_steps
        out = np.empty(n + 1) if out is None else out
        np.multiply(np.arange(n + 1, dtype=float), self.dt_s, out=out)
        return out

    def z_bounds(
        self, t_s: Array, out: tuple[Array, Array, Array, Array] | None = None
    ) -> tuple[Array, Array, Array, Array]:
        """z1, z2, mu1, mu2 of eqs. 4.17/4.18 at times ``t_s`` [s].

        ``z1 = ln(m0 - a T_l t)``, ``z2 = ln(m0 - a T_h t)``, ``mu1 = T_l e^-z1``,
        ``mu2 = T_h e^-z2``; mu in m/s^2. Raises ConfigError where m0 - a T_h t <= 0.
        ``out``: four arrays shaped like ``t_s`` to write into (no allocation).
        """
        a = self.alpha_s_m
        if out is None:
            out = tuple(np.empty(np.shape(t_s)) for _ in range(4))  # type: ignore[assignment]
        z1, z2, mu1, mu2 = out
        # m = m0 - a T t, written into z1/z2 first, then their logarithms
        np.multiply(t_s, -a * self.thrust_max_N, out=z2)
        z2 += self.m0_kg
        if np.min(z2) <= 0.0:
            raise ConfigError(
                "the engine at thrust_max would burn the whole mass before tf; "
                f"allowed tf < m0 g0 Isp / T_h = {self.m0_kg / (a * self.thrust_max_N):.6g} s",
                key="tf",
            )
        np.multiply(t_s, -a * self.thrust_min_N, out=z1)
        z1 += self.m0_kg
        # mu = T / m (eq. 4.17), before the logarithm turns m into z
        np.divide(self.thrust_min_N, z1, out=mu1)
        np.divide(self.thrust_max_N, z2, out=mu2)
        np.log(z1, out=z1)
        np.log(z2, out=z2)
        return z1, z2, mu1, mu2

    def validate(self) -> str | None:
        """Why these numbers cannot be solved (non-finite or out of range), or None.

        This is the input gate run before every solver call: a non-None answer makes the
        solve return ``SolveStatus.INPUT_REJECTED`` without calling any backend.
        """
        scalars = {
            "dt_s": self.dt_s,
            "m0_kg": self.m0_kg,
            "thrust_min_N": self.thrust_min_N,
            "thrust_max_N": self.thrust_max_N,
            "isp_s": self.isp_s,
            "g0_m_s2": self.g0_m_s2,
        }
        for name, value in scalars.items():
            if not (math.isfinite(value) and value > 0.0):
                return f"{name} = {value!r}; allowed finite and > 0"
        if not self.thrust_min_N < self.thrust_max_N:
            return "thrust_min_N must be below thrust_max_N"
        vectors = {
            "r0_m": self.r0_m,
            "v0_m_s": self.v0_m_s,
            "rf_m": self.rf_m,
            "vf_m_s": self.vf_m_s,
            "g_m_s2": self.g_m_s2,
            "r_nominal_m": self.r_nominal_m,
            "pointing_axes": self.pointing_axes,
        }
        for name, vec in vectors.items():
            if not np.all(np.isfinite(vec)):
                return f"{name} has non-finite values"
        s = self.structure
        if s.gravity is GravityModel.LTV:
            if not (math.isfinite(self.mu_m3_s2) and self.mu_m3_s2 > 0.0):
                return f"mu_m3_s2 = {self.mu_m3_s2!r}; allowed finite and > 0 for the LTV model"
            if np.any(np.einsum("ij,ij->i", self.r_nominal_m, self.r_nominal_m) <= 0.0):
                return "r_nominal_m passes through the centre of the body"
        if s.glide_slope and not (0.0 < self.glide_slope_rad < 0.5 * math.pi):
            return f"glide_slope_rad = {self.glide_slope_rad!r}; allowed (0, pi/2)"
        if s.pointing:
            if not (0.0 < self.pointing_max_rad <= math.pi):
                return f"pointing_max_rad = {self.pointing_max_rad!r}; allowed (0, pi]"
            norms = np.sqrt(np.einsum("ij,ij->i", self.pointing_axes, self.pointing_axes))
            if np.any(np.abs(norms - 1.0) > 1e-6):
                return "pointing_axes must be unit vectors"
        if s.dry_mass_floor and not (0.0 < self.dry_mass_kg < self.m0_kg):
            return f"dry_mass_kg = {self.dry_mass_kg!r}; allowed (0, m0_kg)"
        if self.m0_kg - self.alpha_s_m * self.thrust_max_N * self.tf_s <= 0.0:
            return "m0 - a T_h tf <= 0: the slack bounds of eq. 4.18 are undefined"
        return None


def _per_node(value: object, n: int, default: object) -> Array:
    """An (n, 3) float array from None (default row), one 3-vector, or an (n, 3) array."""
    arr = np.asarray(default if value is None else value, dtype=float)
    if arr.shape == (3,):
        return np.tile(arr, (n, 1))
    if arr.shape != (n, 3):
        raise ConfigError(f"expected a 3-vector or an ({n}, 3) array, got shape {arr.shape}")
    return np.array(arr, dtype=float)
