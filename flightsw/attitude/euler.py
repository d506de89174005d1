"""Euler angles, 3-1-2 sequence (thesis eq. 3.2).

Eq. 3.2 as printed equals ``R_y(psi) R_x(theta) R_z(phi)``, where ``R_a(angle)`` is the
elementary frame rotation ``R(q(a, angle))`` of eq. 3.7: first ``phi`` about z (3), then
``theta`` about the new x (1), then ``psi`` about the new y (2). The quaternion equivalent
is ``q(j, psi) (x) q(i, theta) (x) q(k, phi)``. Singular at ``theta = +-90 deg``.
"""

from __future__ import annotations

import math

import numpy as np

from flightsw.attitude.quaternion import Array, _out, quat_from_axis_angle, quat_multiply

_I = np.array([1.0, 0.0, 0.0])
_J = np.array([0.0, 1.0, 0.0])
_K = np.array([0.0, 0.0, 1.0])


def dcm_312(phi_rad: float, theta_rad: float, psi_rad: float, out: Array | None = None) -> Array:
    """Direction cosine matrix ``R_312(phi, theta, psi)`` of eq. 3.2 (angles in radians)."""
    cf, sf = math.cos(phi_rad), math.sin(phi_rad)
    ct, st = math.cos(theta_rad), math.sin(theta_rad)
    cp, sp = math.cos(psi_rad), math.sin(psi_rad)
    m = _out(out, (3, 3))
    m[0, 0] = cp * cf - sp * st * sf
    m[0, 1] = cp * sf + sp * st * cf
    m[0, 2] = -sp * ct
    m[1, 0] = -ct * sf
    m[1, 1] = ct * cf
    m[1, 2] = st
    m[2, 0] = sp * cf + cp * st * sf
    m[2, 1] = sp * sf - cp * st * cf
    m[2, 2] = cp * ct
    return m


def euler_312_from_dcm(R: Array) -> tuple[float, float, float]:
    """Angles ``(phi, theta, psi)`` [rad] with ``dcm_312(phi, theta, psi) == R``.

    ``theta`` in [-pi/2, pi/2]; ``phi`` and ``psi`` in (-pi, pi]. Ill-conditioned near
    ``|theta| = pi/2`` (gimbal lock).
    """
    theta = math.asin(max(-1.0, min(1.0, float(R[1, 2]))))
    phi = math.atan2(-float(R[1, 0]), float(R[1, 1]))
    psi = math.atan2(-float(R[0, 2]), float(R[2, 2]))
    return phi, theta, psi


def quat_from_euler_312(
    phi_rad: float, theta_rad: float, psi_rad: float, out: Array | None = None
) -> Array:
    """Quaternion of eq. 3.2's rotation: ``q(j, psi) (x) q(i, theta) (x) q(k, phi)``."""
    qz = quat_from_axis_angle(_K, phi_rad)
    qx = quat_from_axis_angle(_I, theta_rad)
    qy = quat_from_axis_angle(_J, psi_rad)
    tmp = quat_multiply(qx, qz)
    return quat_multiply(qy, tmp, out=out)
