"""Third-body perturbations of Earth and Sun (thesis eq. 3.30) from the DE421 ephemeris.

``f = mu_b ((R - r) / |R - r|^3 - R / |R|^3)`` with ``R`` the Moon -> body vector and ``r``
the spacecraft position, both in the lunar inertial frame I (the direct and the indirect
term: the Moon itself falls towards the body too).

Positions come from DE421 (``de421.bsp`` of the PyPI package ``skyfield-data``) read with
``jplephem``: Moon -> Earth = (EMB -> Earth) - (EMB -> Moon), Moon -> Sun = (SSB -> Sun) -
(SSB -> EMB) - (EMB -> Moon), ICRF, rotated into I at the epoch by
:func:`ground_sim.environment.moon_rotation.R_I_from_icrf`. For the integrator the vectors
are tabulated once per flight at nodes ``step_s`` apart and evaluated by cubic Hermite
interpolation of position and velocity; with 30 s nodes the interpolation error is at the
floating-point resolution of the vectors themselves (~1e-7 m for the Earth at 4e8 m, ~1e-5 m
for the Sun at 1.5e11 m), tested against jplephem directly.
"""

from __future__ import annotations

import functools
import math
import os
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from ground_sim.environment.moon_rotation import R_I_from_icrf
from ground_sim.timekeeping.epoch import Epoch

Array = NDArray[np.float64]

#: Gravitational parameters [m^3/s^2]: Earth (IERS 2010 / WGS-84 value, the thesis's
#: 3.986e14 of Wertz 2001 to more digits) and Sun (IAU 2009 nominal, TDB-compatible).
GM_EARTH_M3_S2 = 3.986004418e14
GM_SUN_M3_S2 = 1.32712440018e20
BODIES = ("earth", "sun")


def de421_path() -> str:
    """Path of ``de421.bsp`` shipped by ``skyfield-data``."""
    import skyfield_data

    return os.path.join(os.path.dirname(skyfield_data.__file__), "data", "de421.bsp")


@functools.lru_cache(maxsize=1)
def _kernel():
    from jplephem.spk import SPK

    return SPK.open(de421_path())


def moon_to_body_icrf(
    body: str, jd_whole: float | Array, jd_frac: float | Array
) -> tuple[Array, Array]:
    """Moon -> ``body`` position [m] and velocity [m/s] in the ICRF at TDB Julian dates.

    ``jd_whole + jd_frac`` split for precision (jplephem's ``tdb, tdb2``).
    """
    k = _kernel()
    p_m, v_m = k[3, 301].compute_and_differentiate(jd_whole, jd_frac)
    if body == "earth":
        p_b, v_b = k[3, 399].compute_and_differentiate(jd_whole, jd_frac)
        p, v = p_b - p_m, v_b - v_m
    elif body == "sun":
        p_s, v_s = k[0, 10].compute_and_differentiate(jd_whole, jd_frac)
        p_e, v_e = k[0, 3].compute_and_differentiate(jd_whole, jd_frac)
        p, v = p_s - p_e - p_m, v_s - v_e - v_m
    else:
        raise ValueError(f"unknown body {body!r}; allowed {BODIES}")
    return np.asarray(p) * 1e3, np.asarray(v) * (1e3 / 86400.0)


@dataclass(frozen=True)
class ThirdBodyTable:
    """Moon -> body positions [m] and velocities [m/s] in I at ``t_k = k step_s`` after
    the epoch, ``k = 0..n-1``, for the bodies in ``bodies`` (arrays ``(n_bodies, n, 3)``)."""

    bodies: tuple[str, ...]
    gm_m3_s2: Array
    step_s: float
    pos_I_m: Array
    vel_I_m_s: Array

    @classmethod
    def build(
        cls, epoch: Epoch, span_s: float, bodies: tuple[str, ...] = BODIES, step_s: float = 30.0
    ) -> ThirdBodyTable:
        """Tabulate ``bodies`` over ``[0, span_s]`` (plus one node) from DE421."""
        n = math.ceil(span_s / step_s) + 2
        t = np.arange(n) * step_s
        R = R_I_from_icrf(epoch.days_from_j2000_tdb)
        pos = np.zeros((len(bodies), n, 3))
        vel = np.zeros((len(bodies), n, 3))
        whole = np.full(n, epoch.jd_tdb_whole)
        frac = epoch.jd_tdb_frac + t / 86400.0
        gms = []
        for i, b in enumerate(bodies):
            p, v = moon_to_body_icrf(b, whole, frac)
            pos[i] = (R @ p).T
            vel[i] = (R @ v).T
            gms.append(GM_EARTH_M3_S2 if b == "earth" else GM_SUN_M3_S2)
        return cls(tuple(bodies), np.array(gms), float(step_s), pos, vel)

    @property
    def span_s(self) -> float:
        """Last time [s] that can be interpolated."""
        return (self.pos_I_m.shape[1] - 1) * self.step_s

    def position_I(self, body: str, t_s: float) -> Array:
        """Moon -> ``body`` in I [m] at ``t_s`` after the epoch (cubic Hermite)."""
        i = self.bodies.index(body)
        out = np.zeros(3)
        hermite_position(t_s, self.step_s, self.pos_I_m[i], self.vel_I_m_s[i], out)
        return out


@numba.njit(cache=True, nogil=True)
def hermite_position(t_s: float, step_s: float, pos: Array, vel: Array, out: Array) -> None:
    """Cubic Hermite interpolation of tabulated position/velocity at ``t_s`` into ``out``."""
    n = pos.shape[0]
    x = t_s / step_s
    i = math.floor(x)
    if i < 0:
        i = 0
    if i > n - 2:
        i = n - 2
    s = x - i
    s2 = s * s
    s3 = s2 * s
    h00 = 2.0 * s3 - 3.0 * s2 + 1.0
    h10 = s3 - 2.0 * s2 + s
    h01 = -2.0 * s3 + 3.0 * s2
    h11 = s3 - s2
    for j in range(3):
        out[j] = (
            h00 * pos[i, j]
            + h10 * step_s * vel[i, j]
            + h01 * pos[i + 1, j]
            + h11 * step_s * vel[i + 1, j]
        )


@numba.njit(cache=True, nogil=True)
def third_body_accel(r_x: float, r_y: float, r_z: float, R: Array, gm: float, out: Array) -> None:
    """Eq. 3.30 added into ``out`` [m/s^2]: ``gm ((R - r)/|R - r|^3 - R/|R|^3)``."""
    dx = R[0] - r_x
    dy = R[1] - r_y
    dz = R[2] - r_z
    d2 = dx * dx + dy * dy + dz * dz
    kd = gm / (d2 * math.sqrt(d2))
    R2 = R[0] * R[0] + R[1] * R[1] + R[2] * R[2]
    kR = gm / (R2 * math.sqrt(R2))
    out[0] += kd * dx - kR * R[0]
    out[1] += kd * dy - kR * R[1]
    out[2] += kd * dz - kR * R[2]


def third_body_accel_I(r_I_m: Array, R_I_m: Array, gm_m3_s2: float) -> Array:
    """Eq. 3.30 [m/s^2] for one body at spacecraft position ``r_I_m`` (Moon -> body ``R_I_m``)."""
    out = np.zeros(3)
    third_body_accel(
        float(r_I_m[0]),
        float(r_I_m[1]),
        float(r_I_m[2]),
        np.asarray(R_I_m, dtype=float),
        float(gm_m3_s2),
        out,
    )
    return out
