"""Frames I, C, L, V, B and their rotations (thesis 3.1, 3.2, 3.4)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from flightsw.attitude import (
    MOON_SIDEREAL_RATE_RAD_S,
    SiteFrame,
    cartesian_from_spherical,
    dcm_from_quat,
    dcm_LC,
    quat_BV_from_ypr,
    quat_CI,
    quat_from_axis_angle,
    quat_LC,
    quat_multiply,
    quat_VC,
    spherical_from_cartesian,
)
from tests.strategies import vectors3

lats = st.floats(min_value=-1.5, max_value=1.5)
lons = st.floats(min_value=-math.pi, max_value=math.pi)
times = st.floats(min_value=0.0, max_value=3.0e5)


@given(lats, lons)
def test_landing_frame_axes_point_south_east_up(lat, lon):
    R = dcm_LC(lat, lon)
    up = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
    east = np.array([-math.sin(lon), math.cos(lon), 0.0])
    north = np.cross(up, east)
    # rows of R_LC are the L axes expressed in C
    np.testing.assert_allclose(R[0], -north, atol=1e-12)  # x south
    np.testing.assert_allclose(R[1], east, atol=1e-12)  # y east
    np.testing.assert_allclose(R[2], up, atol=1e-12)  # z zenith
    np.testing.assert_allclose(np.cross(R[0], R[1]), R[2], atol=1e-12)  # eq. 3.1


@given(times)
def test_corotating_frame_keeps_prime_meridian(t):
    """A point fixed on the prime meridian (x_C) moves eastward in I at the sidereal rate."""
    R_CI = dcm_from_quat(quat_CI(t))
    x_I = R_CI.T @ np.array([1.0, 0.0, 0.0])
    ang = MOON_SIDEREAL_RATE_RAD_S * t
    np.testing.assert_allclose(x_I, [math.cos(ang), math.sin(ang), 0.0], atol=1e-12)


def test_equatorial_surface_speed_about_4_6_m_s():
    """Ch. 6: the equator moves at about 4.6 m/s."""
    assert abs(MOON_SIDEREAL_RATE_RAD_S * 1737.4e3 - 4.6) < 0.05


@given(lats, lons, times, vectors3(scale=5.0e5), vectors3(scale=2.0e3))
def test_I_C_L_round_trip_identity(lat, lon, t, r_L, v_L):
    frame = SiteFrame(lat, lon, 1737.4e3)
    r_I, v_I = frame.state_I_from_L(r_L, v_L, t)
    r2, v2 = frame.state_L_from_I(r_I, v_I, t)
    np.testing.assert_allclose(r2, r_L, atol=1e-12 * 3e6)
    np.testing.assert_allclose(v2, v_L, atol=1e-12 * 3e3)


@given(lats, lons, times)
def test_site_is_origin_of_L_and_moves_with_surface(lat, lon, t):
    frame = SiteFrame(lat, lon, 1737.4e3)
    r_I, v_I = frame.state_I_from_L(np.zeros(3), np.zeros(3), t)
    assert abs(np.linalg.norm(r_I) - 1737.4e3) < 1e-6
    w = np.array([0, 0, MOON_SIDEREAL_RATE_RAD_S])
    np.testing.assert_allclose(v_I, np.cross(w, r_I), atol=1e-9)


@given(st.floats(1.0e6, 3.0e6), lats, lons)
def test_spherical_cartesian_round_trip(radius, lat, lon):
    r = cartesian_from_spherical(radius, lat, lon)
    rr, la, lo = spherical_from_cartesian(r)
    assert abs(rr - radius) < 1e-8
    assert abs(la - lat) < 1e-12
    assert abs(math.remainder(lo - lon, 2 * math.pi)) < 1e-12


@given(lats, lons)
def test_local_vertical_frame_equals_site_frame_at_same_place(lat, lon):
    r_C = cartesian_from_spherical(1750e3, lat, lon)
    np.testing.assert_allclose(
        dcm_from_quat(quat_VC(r_C)), dcm_from_quat(quat_LC(lat, lon)), atol=1e-12
    )


@given(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(-3.0, 3.0))
def test_eq_3_14_yaw_then_pitch_then_roll(roll, pitch, yaw):
    q = quat_BV_from_ypr(roll, pitch, yaw)

    def elem(axis, a):
        return dcm_from_quat(quat_from_axis_angle(np.eye(3)[axis], a))

    np.testing.assert_allclose(
        dcm_from_quat(q), elem(0, roll) @ elem(1, pitch) @ elem(2, yaw), atol=1e-12
    )


@given(lats, lons, times)
def test_eq_3_15_chain_I_to_B(lat, lon, t):
    """q_BI = q_BV (x) q_VC (x) q_CI composes the DCMs in order (eq. 3.15)."""
    q_bv = quat_BV_from_ypr(0.1, -0.2, 0.3)
    q_vc = quat_LC(lat, lon)
    q_ci = quat_CI(t)
    q_bi = quat_multiply(q_bv, quat_multiply(q_vc, q_ci))
    R = dcm_from_quat(q_bv) @ dcm_from_quat(q_vc) @ dcm_from_quat(q_ci)
    np.testing.assert_allclose(dcm_from_quat(q_bi), R, atol=1e-12)
