"""Quaternion algebra, Shuster convention (thesis 3.3, eqs. 3.4-3.10, 3.16, 3.17, 3.32)."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from flightsw.attitude import (
    dcm_312,
    dcm_from_quat,
    euler_312_from_dcm,
    quat_conjugate,
    quat_continuous,
    quat_error,
    quat_from_axis_angle,
    quat_from_dcm,
    quat_from_euler_312,
    quat_kinematics,
    quat_multiply,
    quat_normalize,
    quat_rotate,
    skew,
)
from tests.strategies import angles, unit_quaternions, vectors3


def eq_3_6a(q: np.ndarray) -> np.ndarray:
    """Eq. 3.6a written out independently: (q4^2 - q.q) I + 2 q q^T - 2 q4 [q x]."""
    v, s = q[:3], q[3]
    qx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return (s * s - v @ v) * np.eye(3) + 2.0 * np.outer(v, v) - 2.0 * s * qx


@given(unit_quaternions())
def test_dcm_is_proper_orthonormal(q):
    R = dcm_from_quat(q)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert abs(np.linalg.det(R) - 1.0) < 1e-12


@given(unit_quaternions())
def test_eq_3_7_equals_eq_3_6a(q):
    np.testing.assert_allclose(dcm_from_quat(q), eq_3_6a(q), atol=1e-14)


@given(unit_quaternions(), unit_quaternions())
def test_product_composes_dcms_eq_3_9(q_b, q_a):
    np.testing.assert_allclose(
        dcm_from_quat(quat_multiply(q_b, q_a)), dcm_from_quat(q_b) @ dcm_from_quat(q_a), atol=1e-12
    )


@given(unit_quaternions(), unit_quaternions())
def test_product_matches_matrix_form_eq_3_10c(q_b, q_a):
    b1, b2, b3, b4 = q_b
    M = np.array([[b4, b3, -b2, b1], [-b3, b4, b1, b2], [b2, -b1, b4, b3], [-b1, -b2, -b3, b4]])
    np.testing.assert_allclose(quat_multiply(q_b, q_a), M @ q_a, atol=1e-14)


@given(unit_quaternions())
def test_q_and_minus_q_same_rotation(q):
    np.testing.assert_allclose(dcm_from_quat(q), dcm_from_quat(-q), atol=1e-15)


@given(unit_quaternions())
def test_inverse_eq_3_16_3_17(q):
    qi = quat_conjugate(q)
    np.testing.assert_allclose(dcm_from_quat(qi), dcm_from_quat(q).T, atol=1e-14)
    ident = quat_multiply(qi, q)
    np.testing.assert_allclose(np.abs(ident), [0, 0, 0, 1], atol=1e-14)


@given(unit_quaternions(), vectors3(scale=100.0))
def test_rotate_without_matrix(q, v):
    np.testing.assert_allclose(quat_rotate(q, v), dcm_from_quat(q) @ v, atol=1e-11)


@given(unit_quaternions())
def test_dcm_to_quat_round_trip(q):
    q2 = quat_from_dcm(dcm_from_quat(q))
    np.testing.assert_allclose(q2 * np.sign(q2 @ q), q, atol=1e-12)


@given(unit_quaternions())
def test_scipy_reference_convention(q):
    """scipy's ``Rotation.from_quat`` also takes [x, y, z, w], scalar last; its
    ``as_matrix()`` is the *active* rotation (body vectors into the reference frame), so
    our passive eq. 3.7 DCM is its transpose: ``R(q) = Rotation.from_quat(q).as_matrix().T``."""
    np.testing.assert_allclose(Rotation.from_quat(q).as_matrix().T, dcm_from_quat(q), atol=1e-12)


def test_axis_angle_eq_3_4_and_elementary_rotation():
    q = quat_from_axis_angle(np.array([0.0, 0.0, 2.0]), np.radians(30.0))
    np.testing.assert_allclose(q, [0, 0, np.sin(np.radians(15)), np.cos(np.radians(15))])
    # frame rotated +30 deg about z: the vector x_ref appears at -30 deg in the new frame
    np.testing.assert_allclose(
        dcm_from_quat(q) @ [1.0, 0.0, 0.0], [np.cos(np.radians(30)), -np.sin(np.radians(30)), 0]
    )


@given(angles, st.floats(-1.4, 1.4), angles)
def test_euler_312_round_trip_away_from_singularity(phi, theta, psi):
    R = dcm_312(phi, theta, psi)
    np.testing.assert_allclose(euler_312_from_dcm(R), (phi, theta, psi), atol=1e-9)
    np.testing.assert_allclose(dcm_from_quat(quat_from_euler_312(phi, theta, psi)), R, atol=1e-12)


@given(angles, st.floats(-1.4, 1.4), angles)
def test_eq_3_2_is_z_then_x_then_y(phi, theta, psi):
    """Eq. 3.2 = R_y(psi) R_x(theta) R_z(phi) with elementary frame rotations (scipy's
    intrinsic 'ZXY' active rotation, transposed)."""
    active = Rotation.from_euler("ZXY", [phi, theta, psi]).as_matrix()
    np.testing.assert_allclose(dcm_312(phi, theta, psi), active.T, atol=1e-12)


@given(unit_quaternions(), vectors3(scale=0.5))
def test_kinematics_eq_3_32_matches_finite_difference_of_R(q, w):
    """d/dt R(q) = -[w x] R(q) for body rate w (R maps inertial into body)."""
    h = 1e-6
    qdot = quat_kinematics(q, w)
    R_plus = dcm_from_quat(q + h * qdot)
    R_minus = dcm_from_quat(q - h * qdot)
    dR = (R_plus - R_minus) / (2 * h)
    np.testing.assert_allclose(dR, -skew(w) @ dcm_from_quat(q), atol=1e-7)


@given(unit_quaternions(), vectors3(scale=0.5))
def test_kinematics_exact_for_constant_rate(q, w):
    """Integrating eq. 3.32 with the matrix exponential equals composing the rotation."""
    t = 0.7
    Om = 0.5 * np.array(
        [
            [0, w[2], -w[1], w[0]],
            [-w[2], 0, w[0], w[1]],
            [w[1], -w[0], 0, w[2]],
            [-w[0], -w[1], -w[2], 0],
        ]
    )
    q_t = expm(Om * t) @ q
    dq = (
        quat_from_axis_angle(w, np.linalg.norm(w) * t)
        if np.linalg.norm(w) > 0
        else np.array([0, 0, 0, 1.0])
    )
    np.testing.assert_allclose(dcm_from_quat(q_t), dcm_from_quat(quat_multiply(dq, q)), atol=1e-10)
    np.testing.assert_allclose(Om @ q, quat_kinematics(q, w), atol=1e-14)


@given(unit_quaternions(), unit_quaternions())
def test_error_quaternion_eq_7_4(q_c, q):
    e = quat_error(q_c, q)
    np.testing.assert_allclose(e, quat_multiply(q, quat_conjugate(q_c)), atol=1e-14)
    np.testing.assert_allclose(np.abs(quat_error(q, q)), [0, 0, 0, 1], atol=1e-14)


@given(unit_quaternions(), unit_quaternions())
def test_hemisphere_continuity(q, q_prev):
    r = quat_continuous(q, q_prev)
    assert r @ q_prev >= 0.0
    np.testing.assert_allclose(dcm_from_quat(r), dcm_from_quat(q), atol=1e-15)


def test_out_variants_write_in_place_without_new_buffers():
    q = quat_normalize(np.array([0.1, -0.2, 0.3, 0.9]))
    out4, out33, out3 = np.empty(4), np.empty((3, 3)), np.empty(3)
    assert quat_multiply(q, q, out=out4) is out4
    assert dcm_from_quat(q, out=out33) is out33
    assert quat_rotate(q, np.ones(3), out=out3) is out3
    assert quat_kinematics(q, np.ones(3), out=out4) is out4
    assert quat_normalize(q, out=out4) is out4


def test_normalize_rejects_zero_and_nan():
    import pytest

    with pytest.raises(ValueError):
        quat_normalize(np.zeros(4))
    with pytest.raises(ValueError):
        quat_normalize(np.array([np.nan, 0, 0, 1.0]))
