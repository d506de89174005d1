"""Quaternion algebra in Shuster's convention (thesis 3.3, eqs. 3.4-3.10, 3.16, 3.17, 3.32).

``q = [q1, q2, q3, q4]``: vector part first, scalar ``q4`` last. ``R(q)`` of eq. 3.7 maps
vectors of the reference frame into the rotated frame (``v_B = R(q_BI) v_I``). The product
``q_B (x) q_A`` (eq. 3.10) is rotation A followed by rotation B, so that
``R(q_B (x) q_A) = R(q_B) R(q_A)`` (eq. 3.9).

Every function takes an optional ``out`` array and writes into it without allocating, so
the flight software can call them from a step with preallocated buffers. The arithmetic
is scalar Python on purpose: for 3- and 4-vectors it is faster than numpy dispatch.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def _out(out: Array | None, shape: tuple[int, ...]) -> Array:
    return np.empty(shape) if out is None else out


def skew(v: Array, out: Array | None = None) -> Array:
    """Cross-product matrix ``[v x]`` (eq. 3.6b): ``skew(a) @ b == cross(a, b)``."""
    m = _out(out, (3, 3))
    x, y, z = float(v[0]), float(v[1]), float(v[2])
    m[0, 0] = 0.0
    m[0, 1] = -z
    m[0, 2] = y
    m[1, 0] = z
    m[1, 1] = 0.0
    m[1, 2] = -x
    m[2, 0] = -y
    m[2, 1] = x
    m[2, 2] = 0.0
    return m


def quat_from_axis_angle(axis: Array, angle_rad: float, out: Array | None = None) -> Array:
    """Quaternion of an eigen-rotation (eq. 3.4): ``[e sin(theta/2), cos(theta/2)]``.

    ``axis`` is normalised here; ``angle_rad`` in radians.
    """
    q = _out(out, (4,))
    ex, ey, ez = float(axis[0]), float(axis[1]), float(axis[2])
    n = math.sqrt(ex * ex + ey * ey + ez * ez)
    if n == 0.0:
        raise ValueError("rotation axis must be non-zero")
    s = math.sin(0.5 * angle_rad) / n
    q[0] = ex * s
    q[1] = ey * s
    q[2] = ez * s
    q[3] = math.cos(0.5 * angle_rad)
    return q


def quat_multiply(q_B: Array, q_A: Array, out: Array | None = None) -> Array:
    """``q_C = q_B (x) q_A`` (eq. 3.10b): rotation A first, then B.

    ``q_C[:3] = q4A qB + q4B qA + qA x qB``, ``q_C[3] = q4A q4B - qA . qB``.
    ``out`` may alias neither input.
    """
    b1, b2, b3, b4 = float(q_B[0]), float(q_B[1]), float(q_B[2]), float(q_B[3])
    a1, a2, a3, a4 = float(q_A[0]), float(q_A[1]), float(q_A[2]), float(q_A[3])
    q = _out(out, (4,))
    q[0] = a4 * b1 + b4 * a1 + (a2 * b3 - a3 * b2)
    q[1] = a4 * b2 + b4 * a2 + (a3 * b1 - a1 * b3)
    q[2] = a4 * b3 + b4 * a3 + (a1 * b2 - a2 * b1)
    q[3] = a4 * b4 - (a1 * b1 + a2 * b2 + a3 * b3)
    return q


def quat_conjugate(q: Array, out: Array | None = None) -> Array:
    """Inverse rotation of a unit quaternion (eq. 3.16): ``[-q_vec, q4]``."""
    r = _out(out, (4,))
    r[0] = -q[0]
    r[1] = -q[1]
    r[2] = -q[2]
    r[3] = q[3]
    return r


def quat_normalize(q: Array, out: Array | None = None) -> Array:
    """Unit quaternion ``q / |q|`` (eq. 3.5). Raises on a zero or non-finite norm."""
    n = math.sqrt(float(q[0]) ** 2 + float(q[1]) ** 2 + float(q[2]) ** 2 + float(q[3]) ** 2)
    if not (n > 0.0 and math.isfinite(n)):
        raise ValueError("quaternion norm must be finite and non-zero")
    r = _out(out, (4,))
    inv = 1.0 / n
    r[0] = q[0] * inv
    r[1] = q[1] * inv
    r[2] = q[2] * inv
    r[3] = q[3] * inv
    return r


def dcm_from_quat(q: Array, out: Array | None = None) -> Array:
    """Direction cosine matrix ``R(q)`` of eq. 3.7 (maps reference-frame vectors into the
    rotated frame): ``R = (q4^2 - q.q) I + 2 q q^T - 2 q4 [q x]`` (eq. 3.6a)."""
    q1, q2, q3, q4 = float(q[0]), float(q[1]), float(q[2]), float(q[3])
    m = _out(out, (3, 3))
    m[0, 0] = 1.0 - 2.0 * (q2 * q2 + q3 * q3)
    m[0, 1] = 2.0 * (q1 * q2 + q3 * q4)
    m[0, 2] = 2.0 * (q1 * q3 - q2 * q4)
    m[1, 0] = 2.0 * (q2 * q1 - q3 * q4)
    m[1, 1] = 1.0 - 2.0 * (q1 * q1 + q3 * q3)
    m[1, 2] = 2.0 * (q2 * q3 + q1 * q4)
    m[2, 0] = 2.0 * (q3 * q1 + q2 * q4)
    m[2, 1] = 2.0 * (q3 * q2 - q1 * q4)
    m[2, 2] = 1.0 - 2.0 * (q1 * q1 + q2 * q2)
    return m


def quat_from_dcm(R: Array, out: Array | None = None) -> Array:
    """Unit quaternion with ``R(q) == R`` (inverse of eq. 3.7), Shepperd's method.

    The sign is chosen with ``q4 >= 0`` where that is unambiguous.
    """
    r00, r01, r02 = float(R[0, 0]), float(R[0, 1]), float(R[0, 2])
    r10, r11, r12 = float(R[1, 0]), float(R[1, 1]), float(R[1, 2])
    r20, r21, r22 = float(R[2, 0]), float(R[2, 1]), float(R[2, 2])
    tr = r00 + r11 + r22
    q = _out(out, (4,))
    # R = R(q) of eq. 3.7:  r12 - r21 = 4 q1 q4,  r20 - r02 = 4 q2 q4,  r01 - r10 = 4 q3 q4
    if tr >= r00 and tr >= r11 and tr >= r22:
        q4 = 0.5 * math.sqrt(max(1.0 + tr, 0.0))
        f = 0.25 / q4
        q[0], q[1], q[2], q[3] = (r12 - r21) * f, (r20 - r02) * f, (r01 - r10) * f, q4
    elif r00 >= r11 and r00 >= r22:
        q1 = 0.5 * math.sqrt(max(1.0 + 2.0 * r00 - tr, 0.0))
        f = 0.25 / q1
        q[0], q[1], q[2], q[3] = q1, (r01 + r10) * f, (r02 + r20) * f, (r12 - r21) * f
    elif r11 >= r22:
        q2 = 0.5 * math.sqrt(max(1.0 + 2.0 * r11 - tr, 0.0))
        f = 0.25 / q2
        q[0], q[1], q[2], q[3] = (r01 + r10) * f, q2, (r12 + r21) * f, (r20 - r02) * f
    else:
        q3 = 0.5 * math.sqrt(max(1.0 + 2.0 * r22 - tr, 0.0))
        f = 0.25 / q3
        q[0], q[1], q[2], q[3] = (r02 + r20) * f, (r12 + r21) * f, q3, (r01 - r10) * f
    if q[3] < 0.0:
        q *= -1.0
    return q


def quat_rotate(q_BA: Array, v_A: Array, out: Array | None = None) -> Array:
    """``v_B = R(q_BA) v_A`` without forming the matrix (same numbers as eq. 3.7)."""
    q1, q2, q3, q4 = float(q_BA[0]), float(q_BA[1]), float(q_BA[2]), float(q_BA[3])
    x, y, z = float(v_A[0]), float(v_A[1]), float(v_A[2])
    # eq. 3.6a applied to v:  R v = (q4^2 - q.q) v + 2 (q.v) q - 2 q4 (q x v)
    s = q4 * q4 - (q1 * q1 + q2 * q2 + q3 * q3)
    d2 = 2.0 * (q1 * x + q2 * y + q3 * z)
    cx = q2 * z - q3 * y
    cy = q3 * x - q1 * z
    cz = q1 * y - q2 * x
    r = _out(out, (3,))
    r[0] = s * x + d2 * q1 - 2.0 * q4 * cx
    r[1] = s * y + d2 * q2 - 2.0 * q4 * cy
    r[2] = s * z + d2 * q3 - 2.0 * q4 * cz
    return r


def quat_kinematics(q_BI: Array, omega_B: Array, out: Array | None = None) -> Array:
    """Attitude kinematics (eq. 3.32): ``dq/dt = 1/2 [q4 w + q x w ; -w . q]``.

    ``q_BI`` body attitude w.r.t. inertial space, ``omega_B`` body rate in B [rad/s];
    returns dq/dt [1/s].
    """
    q1, q2, q3, q4 = float(q_BI[0]), float(q_BI[1]), float(q_BI[2]), float(q_BI[3])
    w1, w2, w3 = float(omega_B[0]), float(omega_B[1]), float(omega_B[2])
    d = _out(out, (4,))
    d[0] = 0.5 * (q4 * w1 + (q2 * w3 - q3 * w2))
    d[1] = 0.5 * (q4 * w2 + (q3 * w1 - q1 * w3))
    d[2] = 0.5 * (q4 * w3 + (q1 * w2 - q2 * w1))
    d[3] = -0.5 * (w1 * q1 + w2 * q2 + w3 * q3)
    return d


def quat_error(q_cmd: Array, q: Array, out: Array | None = None) -> Array:
    """Attitude error quaternion of eq. 7.3/7.4: ``q_e = q (x) q_cmd^-1``.

    Zero vector part when the actual attitude ``q`` equals the commanded ``q_cmd``.
    """
    c1, c2, c3, c4 = float(q_cmd[0]), float(q_cmd[1]), float(q_cmd[2]), float(q_cmd[3])
    q1, q2, q3, q4 = float(q[0]), float(q[1]), float(q[2]), float(q[3])
    e = _out(out, (4,))
    e[0] = c4 * q1 + c3 * q2 - c2 * q3 - c1 * q4
    e[1] = -c3 * q1 + c4 * q2 + c1 * q3 - c2 * q4
    e[2] = c2 * q1 - c1 * q2 + c4 * q3 - c3 * q4
    e[3] = c1 * q1 + c2 * q2 + c3 * q3 + c4 * q4
    return e


def quat_continuous(q: Array, q_prev: Array, out: Array | None = None) -> Array:
    """``q`` or ``-q`` (the same attitude), whichever lies in ``q_prev``'s hemisphere."""
    r = _out(out, (4,))
    dot = float(q[0] * q_prev[0] + q[1] * q_prev[1] + q[2] * q_prev[2] + q[3] * q_prev[3])
    s = -1.0 if dot < 0.0 else 1.0
    r[0] = s * q[0]
    r[1] = s * q[1]
    r[2] = s * q[2]
    r[3] = s * q[3]
    return r
