"""Lunar gravity: point mass (eq. 3.25) and spherical harmonics (eqs. 3.23, 3.24, 3.26).

The potential of eq. 3.23 in the thesis's sign (``U = -V``) with fully normalised
coefficients and Legendre functions (eq. 3.24)::

    V(r, phi, lambda) = GM/r sum_{n=0}^{N} (R/r)^n sum_{m=0}^{n}
                        Pbar_nm(sin phi) (C_nm cos(m lambda) + S_nm sin(m lambda))

with ``C_00 = 1`` (the central term), and the acceleration ``f = -grad U = grad V``
(eq. 3.26), returned in the body-fixed frame of the coefficients.

Why it cannot overflow (the thesis stopped near degree 150 through the factorials of
eqs. 3.23c/3.24): no factorial is ever formed. The Legendre functions are computed by
the fully normalised forward-column recursion of Holmes & Featherstone (2002, J. Geodesy
76:279) on the *scaled* functions ``Pbar_nm / cos(phi)^m``, which stay O(1) for every
degree, and the ``cos(phi)^m`` factors are applied by a Horner scheme over the order, so
small numbers underflow gracefully to zero instead of producing NaN. The radial factor
``(R/r)^n`` is folded into the recursion. Derivatives use H&F's eq. 14 for m >= 1
(``u dP/dtheta = n t P_nm - f_nm P_n-1,m``) and, for the zonal terms, the exact identity
``dPbar_n0/dphi = sqrt(n(n+1)/2) Pbar_n1``, so no ``1/cos(phi)`` appears anywhere and the
poles are regular.

The kernel runs column by column (order outer, degree inner) over coefficient arrays
stored in that order, with scalar accumulators per column, so the summation order is fixed
and results are bit-reproducible. It is compiled with numba (``fastmath`` limited to FMA
contraction): the same recursion vectorised with numpy costs ~1.7 ms per evaluation at
degree 100 against ~11 us compiled (docs/truth_model.md has the measurements).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from flightsw.errors import ConfigError
from ground_sim.environment.gravity_field import GravityField

Array = NDArray[np.float64]


def point_mass_accel(r_m: Array, gm_m3_s2: float, out: Array | None = None) -> Array:
    """Spherical-Moon acceleration ``-GM r / |r|^3`` [m/s^2] (gradient of eq. 3.25)."""
    x, y, z = float(r_m[0]), float(r_m[1]), float(r_m[2])
    r2 = x * x + y * y + z * z
    k = -gm_m3_s2 / (r2 * math.sqrt(r2))
    a = np.empty(3) if out is None else out
    a[0] = k * x
    a[1] = k * y
    a[2] = k * z
    return a


def recursion_coefficients(degree: int) -> tuple[Array, Array, Array]:
    """``a_nm, b_nm, f_nm`` of Holmes & Featherstone (2002) eqs. 11-14 as ``[n, m]`` arrays.

    ``a``/``b`` drive the column recursion of the scaled functions (zero on the diagonal,
    ``b = 0`` on the first sub-diagonal), ``f`` the derivative (zero on the diagonal).
    """
    n = np.arange(degree + 1, dtype=float)[:, None]
    m = np.arange(degree + 1, dtype=float)[None, :]
    low = n > m
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(low, np.sqrt((2 * n - 1) * (2 * n + 1) / ((n - m) * (n + m))), 0.0)
        b = np.where(
            n - m > 1,
            np.sqrt((2 * n + 1) * (n + m - 1) * (n - m - 1) / ((n - m) * (n + m) * (2 * n - 3))),
            0.0,
        )
        f = np.where(low, np.sqrt((n * n - m * m) * (2 * n + 1) / (2 * n - 1)), 0.0)
    return a, b, f


@numba.njit(cache=True, nogil=True, fastmath={"contract"}, boundscheck=False)
def sh_accel_kernel(
    x: float,
    y: float,
    z: float,
    degree: int,
    gm: float,
    radius: float,
    A: Array,
    B: Array,
    F: Array,
    C: Array,
    S: Array,
    G0: Array,
    work: Array,
    out: Array,
) -> float:
    """Acceleration ``grad V`` [m/s^2] into ``out[0:3]`` (body-fixed Cartesian) and return
    the potential ``V`` [m^2/s^2] at body-fixed ``(x, y, z)`` [m].

    ``A, B, F, C, S`` are column-major triangular arrays (:func:`column_layout`: order
    ``m`` outer, degree ``n = m..N`` inner); ``G0[n] = sqrt(n (n + 1) / 2) C_n0``;
    ``work`` a scratch of at least ``4 (degree + 1)`` floats.
    """
    N = degree
    L = N + 1
    rho_xy2 = x * x + y * y
    r2 = rho_xy2 + z * z
    r = math.sqrt(r2)
    rho_xy = math.sqrt(rho_xy2)
    t = z / r  # sin(latitude)
    u = rho_xy / r  # cos(latitude) >= 0
    if rho_xy > 0.0:
        cl = x / rho_xy
        sl = y / rho_xy
    else:
        cl = 1.0
        sl = 0.0
    rho = radius / r
    rt = rho * t
    rho2 = rho * rho
    v_sum = 0.0
    r_sum = 0.0
    e_sum = 0.0
    n_sum = 0.0
    g0sum = 0.0
    col_v = work[0:L]
    col_r = work[L : 2 * L]
    col_e = work[2 * L : 3 * L]
    col_n = work[3 * L : 4 * L]
    qmm = 1.0  # sectoral q_mm = (R/r)^m Pbar_mm / u^m
    cmm = 1.0  # cos(m lambda)
    smm = 0.0  # sin(m lambda)
    k = 0  # running index into the column-major arrays
    for m in range(L):
        if m == 1:
            qmm = rho * math.sqrt(3.0)
        elif m >= 2:
            qmm = qmm * rho * math.sqrt((2.0 * m + 1.0) / (2.0 * m))
        if m >= 1:
            c_new = cmm * cl - smm * sl
            smm = smm * cl + cmm * sl
            cmm = c_new
        # n = m (sectoral)
        fn = float(m)
        c = C[k]
        s = S[k]
        s2c = qmm * c
        s2s = qmm * s
        snc = fn * s2c
        sns = fn * s2s
        sfc = 0.0
        sfs = 0.0
        q2 = 0.0
        q1 = qmm
        k += 1
        if m == 1:  # zonal latitude derivative: dPbar_n0/dphi = sqrt(n(n+1)/2) Pbar_n1
            g0sum = G0[1] * qmm
            kk = k
            for n in range(2, L):
                q = A[kk] * rt * q1 - B[kk] * rho2 * q2
                g0sum += G0[n] * q
                q2 = q1
                q1 = q
                kk += 1
            q2 = 0.0
            q1 = qmm
        for _n in range(m + 1, L):
            fn += 1.0
            q = A[k] * rt * q1 - B[k] * rho2 * q2
            c = C[k]
            s = S[k]
            qc = q * c
            qs = q * s
            s2c += qc
            s2s += qs
            snc += fn * qc
            sns += fn * qs
            fq = F[k] * q1
            sfc += fq * c
            sfs += fq * s
            q2 = q1
            q1 = q
            k += 1
        col_v[m] = s2c * cmm + s2s * smm
        col_r[m] = (snc + s2c) * cmm + (sns + s2s) * smm
        col_e[m] = m * (s2s * cmm - s2c * smm)
        col_n[m] = t * (snc * cmm + sns * smm) - rho * (sfc * cmm + sfs * smm)
    # Horner over the order in u = cos(latitude): sum_m u^m X_m and sum_{m>=1} u^(m-1) Y_m
    for m in range(N, -1, -1):
        v_sum = v_sum * u + col_v[m]
        r_sum = r_sum * u + col_r[m]
        if m >= 1:
            e_sum = e_sum * u + col_e[m]
            n_sum = n_sum * u + col_n[m]
    k0 = gm / r2
    a_r = -k0 * r_sum
    a_e = k0 * e_sum
    a_n = k0 * (u * g0sum - n_sum)
    # radial, north, east -> Cartesian body-fixed
    out[0] = a_r * u * cl - a_n * t * cl - a_e * sl
    out[1] = a_r * u * sl - a_n * t * sl + a_e * cl
    out[2] = a_r * t + a_n * u
    return gm / r * v_sum


def column_layout(M: Array, degree: int) -> Array:
    """Column-major triangular copy of ``M[n, m]``: ``m = 0..N`` outer, ``n = m..N`` inner."""
    parts = [M[m : degree + 1, m] for m in range(degree + 1)]
    return np.ascontiguousarray(np.concatenate(parts))


class SphericalHarmonicGravity:
    """Spherical-harmonic lunar gravity at degree/order ``degree`` (eqs. 3.23-3.26).

    ``field`` holds the normalised coefficients and the GM/R they belong to; ``gm_m3_s2``
    overrides GM (the scenario's value; the reference scenario uses the GRGM1200A header
    value, so they agree). Degree 0 is the point mass of eq. 3.25.
    """

    def __init__(self, field: GravityField, degree: int, gm_m3_s2: float | None = None) -> None:
        if isinstance(degree, bool) or not isinstance(degree, int | np.integer):
            raise ConfigError(
                f"expected an integer in [0, {field.degree}], got {degree!r}", key="gravity degree"
            )
        if not 0 <= degree <= field.degree:
            raise ConfigError(
                f"{degree!r} is out of range; allowed [0, {field.degree}]", key="gravity degree"
            )
        self.degree = int(degree)
        self.field = field
        self.gm_m3_s2 = float(field.gm_m3_s2 if gm_m3_s2 is None else gm_m3_s2)
        self.radius_m = float(field.radius_m)
        a, b, f = recursion_coefficients(self.degree)
        self.A = column_layout(a, self.degree)
        self.B = column_layout(b, self.degree)
        self.F = column_layout(f, self.degree)
        self.C = column_layout(field.C, self.degree)
        self.S = column_layout(field.S, self.degree)
        n = np.arange(self.degree + 1, dtype=float)
        self.G0 = np.sqrt(n * (n + 1.0) / 2.0) * field.C[: self.degree + 1, 0]
        self.work = np.zeros(4 * (self.degree + 1))
        self._out = np.zeros(3)

    def _evaluate(self, r_C_m: Array, out: Array) -> float:
        """Kernel call: acceleration into ``out``, returns the potential."""
        return sh_accel_kernel(
            float(r_C_m[0]),
            float(r_C_m[1]),
            float(r_C_m[2]),
            self.degree,
            self.gm_m3_s2,
            self.radius_m,
            self.A,
            self.B,
            self.F,
            self.C,
            self.S,
            self.G0,
            self.work,
            out,
        )

    def accel_C(self, r_C_m: Array, out: Array | None = None) -> Array:
        """Acceleration [m/s^2] in the body-fixed frame at body-fixed position ``r_C_m`` [m]."""
        a = np.empty(3) if out is None else out
        self._evaluate(r_C_m, a)
        return a

    def potential(self, r_C_m: Array) -> float:
        """Potential ``V = -U`` of eq. 3.23 [m^2/s^2] at body-fixed ``r_C_m`` [m]."""
        return float(self._evaluate(r_C_m, self._out))
