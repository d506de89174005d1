"""Test-local rigid-body truth model and sensors for the GNC tests (not ground_sim).

Point-mass gravity, thrust along +z_B, Euler's rotation equations, RK4 at the tick rate
with the command held over the tick; sensors with the noise of Table 8.3 (seeded).
Deliberately small: the real truth model is ground_sim's.
"""

from __future__ import annotations

import math

import numpy as np

from flightsw.attitude.quaternion import (
    dcm_from_quat,
    quat_from_axis_angle,
    quat_kinematics,
    quat_multiply,
    quat_normalize,
)
from flightsw.control.guidance_plan import GuidancePlan, PlanFrame
from flightsw.interface import SensorPacket, SensorValid

MU = 4.9028001224453001e12

#: Table 8.3 (1 sigma)
SIGMA_ACCEL = 0.001
SIGMA_GYRO = 2e-6
SIGMA_POS_MBP = 100.0
SIGMA_POS_AP = 0.4
SIGMA_ATT_RAD = math.radians(0.001)


class RigidBodyTruth:
    def __init__(self, r, v, q, mass, J, *, tick_rate=150, mu=MU):
        self.r = np.array(r, float)
        self.v = np.array(v, float)
        self.q = np.array(q, float)
        self.w = np.zeros(3)
        self.m = float(mass)
        self.J = np.array(J, float)
        self.dt = 1.0 / tick_rate
        self.mu = mu
        self.thrust = 0.0
        self.torque = np.zeros(3)
        self.f_B = np.zeros(3)

    def _deriv(self, r, v, q, w):
        R = dcm_from_quat(q)
        a_thrust_I = R[2] * (self.thrust / self.m)
        a = -self.mu * r / np.linalg.norm(r) ** 3 + a_thrust_I
        wd = (self.torque - np.cross(w, self.J * w)) / self.J
        return v, a, quat_kinematics(q, w), wd

    def step(self, thrust, torque, alpha=1.0 / (308.0 * 9.80665)):
        self.thrust = thrust
        self.torque[:] = torque
        h = self.dt
        s = (self.r, self.v, self.q, self.w)
        k1 = self._deriv(*s)
        k2 = self._deriv(*(x + 0.5 * h * k for x, k in zip(s, k1, strict=True)))
        k3 = self._deriv(*(x + 0.5 * h * k for x, k in zip(s, k2, strict=True)))
        k4 = self._deriv(*(x + h * k for x, k in zip(s, k3, strict=True)))
        new = [
            x + h / 6.0 * (a + 2 * b + 2 * c + d)
            for x, a, b, c, d in zip(s, k1, k2, k3, k4, strict=True)
        ]
        self.r, self.v, self.q, self.w = new[0], new[1], quat_normalize(new[2]), new[3]
        self.m -= thrust * alpha * h
        self.f_B = np.array([0.0, 0.0, thrust / self.m])


class Sensors:
    """Fills a SensorPacket from the truth: IMU at ``imu_div``, fixes at ``fix_div``."""

    def __init__(self, seed=0, *, imu_div=3, fix_div=15, sigma_pos=SIGMA_POS_MBP, noise=True):
        self.rng = np.random.default_rng(seed)
        self.imu_div = imu_div
        self.fix_div = fix_div
        self.sigma_pos = sigma_pos
        self.noise = noise
        self.pkt = SensorPacket()

    def fill(self, tick, truth: RigidBodyTruth) -> SensorPacket:
        p = self.pkt
        p.tick = tick
        n = 1.0 if self.noise else 0.0
        valid = p.valid
        if tick % self.imu_div == 0:
            p.imu_tick = tick
            p.imu_f_B_m_s2[:] = truth.f_B + n * self.rng.normal(0, SIGMA_ACCEL, 3)
            p.imu_omega_B_rad_s[:] = truth.w + n * self.rng.normal(0, SIGMA_GYRO, 3)
            valid |= SensorValid.IMU
        if tick % self.fix_div == 0:
            p.vnav_tick = tick
            p.vnav_r_I_m[:] = truth.r + n * self.rng.normal(0, self.sigma_pos, 3)
            dth = n * self.rng.normal(0, SIGMA_ATT_RAD, 3)
            ang = float(np.linalg.norm(dth))
            dq = quat_from_axis_angle(dth, ang) if ang > 0 else np.array([0, 0, 0, 1.0])
            p.star_tick = tick
            p.star_q_BI[:] = quat_multiply(dq, truth.q)
            valid |= SensorValid.STAR_TRACKER | SensorValid.VISUAL_NAV
        p.valid = valid
        return p


def braking_plan(
    plan: GuidancePlan,
    r0,
    v0,
    *,
    n=40,
    node_ticks=750,
    tau=1.9,
    pitch0=0.3,
    pitch1=0.1,
    mu=MU,
    t0_tick=0,
):
    """A feasible inertial plan: ZOH specific thrust of magnitude ``tau`` opposing the
    velocity, tilted up by a pitch that changes linearly, integrated (RK4, 0.05 s) through
    point-mass gravity."""
    plan.begin(n, t0_tick, node_ticks, PlanFrame.I)
    dt = node_ticks / plan.tick_rate_hz
    r = np.array(r0, float)
    v = np.array(v0, float)
    h_hat = np.cross(r, v)
    h_hat /= np.linalg.norm(h_hat)
    sub = 100
    hs = dt / sub

    def acc(rr, a_t):
        return -mu * rr / np.linalg.norm(rr) ** 3 + a_t

    for k in range(n + 1):
        plan.r_m[k] = r
        plan.v_m_s[k] = v
        if k == n:
            break
        up = r / np.linalg.norm(r)
        back = -v / np.linalg.norm(v)
        pitch = pitch0 + (pitch1 - pitch0) * k / max(1, n - 1)
        d = math.cos(pitch) * back + math.sin(pitch) * up
        d -= np.dot(d, h_hat) * h_hat
        d /= np.linalg.norm(d)
        a_t = tau * d
        plan.accel_m_s2[k] = a_t
        for _ in range(sub):
            k1r, k1v = v, acc(r, a_t)
            k2r, k2v = v + 0.5 * hs * k1v, acc(r + 0.5 * hs * k1r, a_t)
            k3r, k3v = v + 0.5 * hs * k2v, acc(r + 0.5 * hs * k2r, a_t)
            k4r, k4v = v + hs * k3v, acc(r + hs * k3r, a_t)
            r = r + hs / 6 * (k1r + 2 * k2r + 2 * k3r + k4r)
            v = v + hs / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    plan.commit(0)
    return plan
