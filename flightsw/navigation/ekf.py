"""The 10-state extended Kalman filter of thesis 8.3 (eqs. 8.1-8.26) with the tuning of 8.4.

State ``x = [r_I (m), v_I (m/s), q_BI]`` (eq. 8.1), inertial frame I, Shuster quaternion
(vector first, scalar last) of the body B with respect to I.

Propagation (eqs. 8.2-8.4, 8.9-8.21), every IMU sample, step ``h``::

    r+ = r + v h
    v+ = v + (R_IB f_B - mu r / |r|^3) h          (f_B: measured specific force, B)
    q+ = q + 1/2 Omega(q) omega_B h               (eq. 8.11 == eq. 3.32)
    P+ = F P F^T + Q                              (F: eqs. 8.16-8.21)

Update (eqs. 8.5-8.8, 8.22-8.26), with ``y = [r_I ; R_IB j ; R_IB k]``: the position fix
(visual navigation) and the star-tracker fix (two body axes in I, from the measured
quaternion) are processed as two sequential blocks. R is block diagonal, so this equals
the joint 9-row update of eq. 8.6-8.8 while letting each sensor be gated on its own.
Covariance in Joseph form (eq. 8.8); the quaternion is re-normalised after propagation and
after each update (8.3).

Sign note (tested against finite differences): with ``R_IB = R(q_BI)^T`` the derivative of
``R_IB a`` with respect to the vector part is ``2[(q.a) I + q a^T - a q^T - q4 [a x]]`` and
with respect to ``q4`` is ``2(q4 a - a x q)``. Eqs. 8.19 and 8.25/8.26 as printed carry the
opposite sign on the ``q4`` terms, i.e. they are the derivative of ``R(q) a``: consistent
with the thesis's kinematics 8.14 only if its ``q`` were ``q_IB``. We implement the
derivative of the function we propagate and observe.

Bad data never raises: a measurement that is missing, not finite, stale, non-unit (star
tracker) or an innovation outlier (normalised innovation squared above a chi-square
threshold) is skipped and reported in :class:`NavFlags`. A bad IMU sample is replaced by
the last good one (``IMU_HELD``).

Memory: every array is allocated in ``__init__``; :meth:`propagate`, :meth:`update_position`
and :meth:`update_attitude` write into them (``out=``, slice assignment).
"""

from __future__ import annotations

import enum
import math

import numpy as np
from numpy.typing import NDArray

from flightsw.attitude.quaternion import quat_kinematics
from flightsw.environment import point_mass_gravity
from flightsw.mission.flightsw_config import NavigationConfig
from flightsw.navigation.linalg import spd_inverse, symmetrize

Array = NDArray[np.float64]

N_STATE = 10
#: Longest gap [propagation periods] :meth:`Ekf.propagate` closes by sub-stepping
#: (50 periods = 1 s at the default 50 Hz); bounds the work of one flight step.
MAX_PROPAGATION_SUBSTEPS = 50
_R = slice(0, 3)
_V = slice(3, 6)
_Q = slice(6, 10)


class NavPhase(enum.IntEnum):
    """Which Q/R set is in force (8.4): MBP from PDI (eqs. 8.28/8.29), AP from the AG
    (eqs. 8.30/8.31)."""

    MBP = 0
    AP = 1


class NavFlags(enum.IntFlag):
    """What the last propagation / update did. Accumulated per step; reset by the caller
    (:meth:`Ekf.clear_flags`)."""

    NONE = 0
    PROPAGATED = 1 << 0
    IMU_HELD = 1 << 1  #: IMU sample missing / non-finite / stale: last good one used
    POS_ACCEPTED = 1 << 2
    POS_MISSING = 1 << 3
    POS_NONFINITE = 1 << 4
    POS_STALE = 1 << 5
    POS_GATED = 1 << 6  #: innovation outlier (chi-square gate)
    ATT_ACCEPTED = 1 << 7
    ATT_MISSING = 1 << 8
    ATT_NONFINITE = 1 << 9
    ATT_STALE = 1 << 10
    ATT_NONUNIT = 1 << 11
    ATT_GATED = 1 << 12
    COV_NOT_SPD = 1 << 13  #: innovation covariance not positive definite: update skipped
    STATE_NONFINITE = 1 << 14  #: propagation produced a non-finite state: step undone
    PROPAGATION_GAP = 1 << 15  #: more than one period h elapsed: propagated in sub-steps


class _Block:
    """Buffers of one measurement block with ``m`` rows."""

    def __init__(self, m: int) -> None:
        self.m = m
        self.H = np.zeros((m, N_STATE))
        self.HT = self.H.T  # a view, made once
        self.y_pred = np.zeros(m)
        self.innov = np.zeros(m)
        self.PHt = np.zeros((N_STATE, m))
        self.S = np.zeros((m, m))
        self.L = np.zeros((m, m))
        self.Sinv = np.zeros((m, m))
        self.Sinv_nu = np.zeros(m)
        self.K = np.zeros((N_STATE, m))
        self.KT = self.K.T
        self.KR = np.zeros((N_STATE, m))
        self.dx = np.zeros(N_STATE)
        self.r_diag = np.zeros(m)
        self.nis = 0.0


class Ekf:
    """The EKF of 8.3. ``mu_m3_s2``: gravitational parameter of the point-mass model;
    ``dt_s``: propagation step h [s] (the IMU / propagation rate group period)."""

    def __init__(self, cfg: NavigationConfig, mu_m3_s2: float, dt_s: float) -> None:
        if not (mu_m3_s2 > 0.0 and dt_s > 0.0):
            raise ValueError("mu_m3_s2 and dt_s must be positive")
        self.cfg = cfg
        self.mu = float(mu_m3_s2)
        self.h = float(dt_s)
        self.x = np.zeros(N_STATE)
        self.r_I_m = self.x[_R]
        self.v_I_m_s = self.x[_V]
        self.q_BI = self.x[_Q]
        self.P = np.zeros((N_STATE, N_STATE))
        self.p_diag = np.zeros(N_STATE)  # telemetry copy of diag(P)
        self._x_prev = np.zeros(N_STATE)
        self._P_prev = np.zeros((N_STATE, N_STATE))
        self._q_mbp = np.array(cfg.q_mbp_diag, dtype=float)
        self._q_ap = np.array(cfg.q_ap_diag, dtype=float)
        self._r_mbp = np.array(cfg.r_mbp_diag, dtype=float)
        self._r_ap = np.array(cfg.r_ap_diag, dtype=float)
        self._p0 = np.array(cfg.p0_diag, dtype=float)
        self.q_diag = np.zeros(N_STATE)  # Q in force
        self._Pd = self.P.reshape(-1)[:: N_STATE + 1]  # writable view of diag(P)
        # propagation buffers
        self.F = np.eye(N_STATE)
        self.FT = self.F.T
        self._FP = np.zeros((N_STATE, N_STATE))
        self._a_I = np.zeros(3)
        self._g_I = np.zeros(3)  # point-mass gravity at the propagated position
        self._qdot = np.zeros(4)
        self._f_B = np.zeros(3)  # IMU sample in use (last good)
        self._w_B = np.zeros(3)
        # update buffers
        self._pos = _Block(3)
        self._att = _Block(6)
        self._q_meas = np.zeros(4)
        self._y_tmp = np.zeros(3)
        self._I = np.eye(N_STATE)
        self._KH = np.zeros((N_STATE, N_STATE))
        self._IKH = np.zeros((N_STATE, N_STATE))
        self._IKHT = self._IKH.T
        self._T = np.zeros((N_STATE, N_STATE))
        self._KRKt = np.zeros((N_STATE, N_STATE))
        self._work = np.zeros((N_STATE, N_STATE))
        self.phase = NavPhase.MBP
        self.flags = NavFlags.NONE
        self.counts = np.zeros(16, dtype=np.int64)  # per-flag-bit counters (telemetry)
        self.last_pos_tick = -(2**62)
        self.last_att_tick = -(2**62)
        self.last_imu_tick = -(2**62)
        self.set_phase(NavPhase.MBP)
        self.F[_R, _V] = np.eye(3) * self.h  # eq. 8.17, constant

    # -- set-up ----------------------------------------------------------------------------
    def reset(
        self, r_I_m: Array, v_I_m_s: Array, q_BI: Array, p0_diag: Array | None = None
    ) -> None:
        """Initial estimate and covariance (eq. 8.27 unless ``p0_diag`` is given); MBP phase."""
        self.r_I_m[:] = r_I_m
        self.v_I_m_s[:] = v_I_m_s
        self.q_BI[:] = q_BI
        self._normalize_q()
        self.P[:] = 0.0
        self._Pd[:] = self._p0 if p0_diag is None else p0_diag
        self.p_diag[:] = self._Pd
        self._f_B[:] = 0.0
        self._w_B[:] = 0.0
        self.flags = NavFlags.NONE
        self.counts[:] = 0
        self.last_pos_tick = -(2**62)
        self.last_att_tick = -(2**62)
        self.last_imu_tick = -(2**62)
        self.set_phase(NavPhase.MBP)

    def set_phase(self, phase: NavPhase) -> None:
        """Switch Q and R (eqs. 8.28/8.29 -> 8.30/8.31 at the AG, 8.4)."""
        self.phase = NavPhase(phase)
        ap = self.phase is NavPhase.AP
        self.q_diag[:] = self._q_ap if ap else self._q_mbp
        r = self._r_ap if ap else self._r_mbp
        self._pos.r_diag[:] = r[0:3]
        self._att.r_diag[:] = r[3:9]

    def clear_flags(self) -> None:
        """Start a new step's flag word."""
        self.flags = NavFlags.NONE

    def _flag(self, bit: NavFlags) -> None:
        self.flags |= bit
        self.counts[int(bit).bit_length() - 1] += 1

    def count(self, bit: NavFlags) -> int:
        """How often ``bit`` was raised since :meth:`reset`."""
        return int(self.counts[int(bit).bit_length() - 1])

    def _normalize_q(self) -> None:
        q = self.q_BI
        n = math.sqrt(float(q[0]) ** 2 + float(q[1]) ** 2 + float(q[2]) ** 2 + float(q[3]) ** 2)
        if n > 0.0 and math.isfinite(n):
            inv = 1.0 / n
            q[0] *= inv
            q[1] *= inv
            q[2] *= inv
            q[3] *= inv

    # -- propagation (eqs. 8.2-8.4, 8.9-8.21) -------------------------------------------------
    def jacobian_F(self, x: Array, f_B: Array, omega_B: Array, out: Array) -> Array:
        """State-transition Jacobian ``F = df/dx`` of eq. 8.15 at ``x`` (eqs. 8.16-8.21,
        sign per module note) into ``out`` (10 x 10; its constant entries are rewritten)."""
        h = self.h
        F = out
        F[:] = 0.0
        for i in range(N_STATE):
            F[i, i] = 1.0
        F[0, 3] = F[1, 4] = F[2, 5] = h  # eq. 8.17
        x0, y0, z0 = float(x[0]), float(x[1]), float(x[2])
        r2 = x0 * x0 + y0 * y0 + z0 * z0
        c = self.mu * h / (r2 * r2 * math.sqrt(r2))  # mu h / |r|^5, eq. 8.18
        F[3, 0] = c * (2 * x0 * x0 - y0 * y0 - z0 * z0)
        F[3, 1] = F[4, 0] = c * 3 * x0 * y0
        F[3, 2] = F[5, 0] = c * 3 * x0 * z0
        F[4, 1] = c * (-x0 * x0 + 2 * y0 * y0 - z0 * z0)
        F[4, 2] = F[5, 1] = c * 3 * y0 * z0
        F[5, 2] = c * (-x0 * x0 - y0 * y0 + 2 * z0 * z0)
        _d_RT_a_dq(x[6:10], f_B, h, F, 3, 6)  # eq. 8.19
        w1, w2, w3 = float(omega_B[0]), float(omega_B[1]), float(omega_B[2])
        hh = 0.5 * h  # eq. 8.21: I + h/2 [[-[w x], w], [-w^T, 0]]
        F[6, 7] = hh * w3
        F[6, 8] = -hh * w2
        F[7, 6] = -hh * w3
        F[7, 8] = hh * w1
        F[8, 6] = hh * w2
        F[8, 7] = -hh * w1
        F[6, 9] = hh * w1
        F[7, 9] = hh * w2
        F[8, 9] = hh * w3
        F[9, 6] = -hh * w1
        F[9, 7] = -hh * w2
        F[9, 8] = -hh * w3
        return F

    def f(self, x: Array, f_B: Array, omega_B: Array, out: Array) -> Array:
        """Propagation function of eq. 8.15 (without re-normalisation) into ``out``."""
        h = self.h
        _rotate_T(x[6:10], f_B, self._a_I)  # R_IB f_B
        g = point_mass_gravity(x, self.mu, out=self._g_I)  # eq. 8.2 (reads x[0:3])
        quat_kinematics(x[6:10], omega_B, out=self._qdot)
        out[0] = float(x[0]) + h * float(x[3])
        out[1] = float(x[1]) + h * float(x[4])
        out[2] = float(x[2]) + h * float(x[5])
        out[3] = float(x[3]) + h * (float(self._a_I[0]) + float(g[0]))
        out[4] = float(x[4]) + h * (float(self._a_I[1]) + float(g[1]))
        out[5] = float(x[5]) + h * (float(self._a_I[2]) + float(g[2]))
        for i in range(4):
            out[6 + i] = float(x[6 + i]) + h * float(self._qdot[i])
        return out

    def propagate(
        self,
        f_B_m_s2: Array,
        omega_B_rad_s: Array,
        *,
        sample_ok: bool = True,
        n_steps: int = 1,
    ) -> None:
        """Propagate over ``n_steps`` periods ``h`` with an IMU sample (specific force in B
        [m/s^2], body rate [rad/s]) held over them. ``sample_ok=False`` or a non-finite
        sample propagates with the last good sample instead (``IMU_HELD``).

        ``n_steps > 1`` (the driver skipped ticks) runs ``n_steps`` sub-steps of ``h``
        (eqs. 8.2-8.4 each, with ``Q`` added per sub-step, so the covariance grows with
        the elapsed time) and raises ``PROPAGATION_GAP``; at most
        :data:`MAX_PROPAGATION_SUBSTEPS` are run (longer gaps leave the estimate behind by
        the rest; the caller sees the flag). No allocation."""
        if sample_ok and _finite3(f_B_m_s2) and _finite3(omega_B_rad_s):
            self._f_B[:] = f_B_m_s2
            self._w_B[:] = omega_B_rad_s
        else:
            self._flag(NavFlags.IMU_HELD)
        if n_steps > 1:
            self._flag(NavFlags.PROPAGATION_GAP)
        n = n_steps if n_steps <= MAX_PROPAGATION_SUBSTEPS else MAX_PROPAGATION_SUBSTEPS
        for _ in range(n if n > 1 else 1):
            if not self._propagate_once():
                break  # non-finite: the step was undone, do not go on with it
        self.p_diag[:] = self._Pd

    def _propagate_once(self) -> bool:
        """One step ``h`` with the IMU sample in use (eqs. 8.2-8.4, 8.15); False when it
        produced a non-finite state (undone, ``STATE_NONFINITE``)."""
        self._x_prev[:] = self.x
        self._P_prev[:] = self.P
        self.jacobian_F(self._x_prev, self._f_B, self._w_B, self.F)
        self.f(self._x_prev, self._f_B, self._w_B, self.x)
        self._normalize_q()
        np.matmul(self.F, self.P, out=self._FP)  # eq. 8.4
        np.matmul(self._FP, self.FT, out=self.P)
        self._Pd += self.q_diag
        symmetrize(self.P, self._work)
        if not (math.isfinite(float(self.x.sum())) and math.isfinite(float(self.P.sum()))):
            self.x[:] = self._x_prev
            self.P[:] = self._P_prev
            self._flag(NavFlags.STATE_NONFINITE)
            return False
        self._flag(NavFlags.PROPAGATED)
        return True

    # -- measurement update (eqs. 8.5-8.8, 8.22-8.26) -------------------------------------------
    def h_attitude(self, q_BI: Array, out: Array) -> Array:
        """``[R_IB j ; R_IB k]`` (eq. 8.22 rows 4-9): the body y and z axes in I."""
        _rotate_T(q_BI, _J, self._y_tmp)
        out[0], out[1], out[2] = self._y_tmp[0], self._y_tmp[1], self._y_tmp[2]
        _rotate_T(q_BI, _K, self._y_tmp)
        out[3], out[4], out[5] = self._y_tmp[0], self._y_tmp[1], self._y_tmp[2]
        return out

    def jacobian_H_attitude(self, q_BI: Array, out: Array) -> Array:
        """Rows 4-9 of H (eqs. 8.23, 8.25, 8.26; sign per module note) into ``out`` (6 x 10)."""
        out[:] = 0.0
        _d_RT_a_dq(q_BI, _J, 1.0, out, 0, 6)
        _d_RT_a_dq(q_BI, _K, 1.0, out, 3, 6)
        return out

    def _apply(self, blk: _Block, gate: float, gated_bit: NavFlags, ok_bit: NavFlags) -> bool:
        np.matmul(self.P, blk.HT, out=blk.PHt)
        np.matmul(blk.H, blk.PHt, out=blk.S)
        for i in range(blk.m):
            blk.S[i, i] += blk.r_diag[i]
        if not spd_inverse(blk.S, blk.L, blk.Sinv):
            self._flag(NavFlags.COV_NOT_SPD)
            return False
        np.matmul(blk.Sinv, blk.innov, out=blk.Sinv_nu)
        nis = 0.0
        for i in range(blk.m):
            nis += float(blk.innov[i]) * float(blk.Sinv_nu[i])
        blk.nis = nis
        if not nis <= gate:
            self._flag(gated_bit)
            return False
        np.matmul(blk.PHt, blk.Sinv, out=blk.K)  # eq. 8.6
        np.matmul(blk.K, blk.innov, out=blk.dx)  # eq. 8.7
        self.x += blk.dx
        np.matmul(blk.K, blk.H, out=self._KH)  # eq. 8.8 (Joseph)
        np.subtract(self._I, self._KH, out=self._IKH)
        np.matmul(self._IKH, self.P, out=self._T)
        np.matmul(self._T, self._IKHT, out=self.P)
        np.multiply(blk.K, blk.r_diag, out=blk.KR)
        np.matmul(blk.KR, blk.KT, out=self._KRKt)
        self.P += self._KRKt
        symmetrize(self.P, self._work)
        self._normalize_q()
        self.p_diag[:] = self._Pd
        self._flag(ok_bit)
        return True

    def update_position(self, r_meas_I_m: Array) -> bool:
        """Visual-navigation position fix in I [m] (rows 1-3 of eqs. 8.22-8.24). Returns
        ``True`` when applied; a non-finite or gated fix is flagged and skipped."""
        if not _finite3(r_meas_I_m):
            self._flag(NavFlags.POS_NONFINITE)
            return False
        b = self._pos
        b.H[:] = 0.0
        b.H[0, 0] = b.H[1, 1] = b.H[2, 2] = 1.0  # eq. 8.24
        for i in range(3):
            b.innov[i] = float(r_meas_I_m[i]) - float(self.x[i])
        return self._apply(
            b, self.cfg.gate_chi2_position, NavFlags.POS_GATED, NavFlags.POS_ACCEPTED
        )

    def update_attitude(self, q_meas_BI: Array) -> bool:
        """Star-tracker fix: measured q_BI, observed as the two body axes ``R_IB j``,
        ``R_IB k`` (eq. 8.22). Non-finite or non-unit quaternions (| |q| - 1 | above
        ``quat_norm_tolerance``) and gated fixes are flagged and skipped."""
        q = q_meas_BI
        if not (_finite3(q) and math.isfinite(float(q[3]))):
            self._flag(NavFlags.ATT_NONFINITE)
            return False
        n = math.sqrt(float(q[0]) ** 2 + float(q[1]) ** 2 + float(q[2]) ** 2 + float(q[3]) ** 2)
        if abs(n - 1.0) > self.cfg.quat_norm_tolerance:
            self._flag(NavFlags.ATT_NONUNIT)
            return False
        inv = 1.0 / n
        for i in range(4):
            self._q_meas[i] = float(q[i]) * inv
        b = self._att
        self.h_attitude(self._q_meas, b.innov)  # y
        self.h_attitude(self.q_BI, b.y_pred)  # h(x)
        np.subtract(b.innov, b.y_pred, out=b.innov)
        self.jacobian_H_attitude(self.q_BI, b.H)
        return self._apply(
            b, self.cfg.gate_chi2_attitude, NavFlags.ATT_GATED, NavFlags.ATT_ACCEPTED
        )

    # -- packet front end -------------------------------------------------------------------
    def propagate_packet(self, pkt: object, n_steps: int = 1) -> None:
        """Propagate with the IMU sample of a :class:`~flightsw.interface.SensorPacket`
        over ``n_steps`` periods (the elapsed time, see :meth:`propagate`); a missing, stale
        (not newer than the last one, or older than ``max_measurement_age_ticks``) or
        non-finite sample is held (``IMU_HELD``)."""
        t = pkt.imu_tick  # type: ignore[attr-defined]
        age = self.cfg.max_measurement_age_ticks
        ok = _fresh(pkt.valid, 1, t, pkt.tick, self.last_imu_tick, age)  # type: ignore[attr-defined]
        if ok:
            self.last_imu_tick = t
        self.propagate(
            pkt.imu_f_B_m_s2,  # type: ignore[attr-defined]
            pkt.imu_omega_B_rad_s,  # type: ignore[attr-defined]
            sample_ok=ok,
            n_steps=n_steps,
        )

    def update_packet(self, pkt: object) -> None:
        """Apply the position and star-tracker fixes of a packet (each checked on its own)."""
        age = self.cfg.max_measurement_age_ticks
        valid = pkt.valid  # type: ignore[attr-defined]
        now = pkt.tick  # type: ignore[attr-defined]
        if not valid & 4:
            self._flag(NavFlags.POS_MISSING)
        elif not _fresh(valid, 4, pkt.vnav_tick, now, self.last_pos_tick, age):  # type: ignore[attr-defined]
            self._flag(NavFlags.POS_STALE)
        else:
            self.last_pos_tick = pkt.vnav_tick  # type: ignore[attr-defined]
            self.update_position(pkt.vnav_r_I_m)  # type: ignore[attr-defined]
        if not valid & 2:
            self._flag(NavFlags.ATT_MISSING)
        elif not _fresh(valid, 2, pkt.star_tick, now, self.last_att_tick, age):  # type: ignore[attr-defined]
            self._flag(NavFlags.ATT_STALE)
        else:
            self.last_att_tick = pkt.star_tick  # type: ignore[attr-defined]
            self.update_attitude(pkt.star_q_BI)  # type: ignore[attr-defined]

    @property
    def omega_B_rad_s(self) -> Array:
        """Body rate in use [rad/s] (the last good gyro sample; the EKF does not estimate
        it): the attitude controller's rate feedback."""
        return self._w_B

    @property
    def nis_position(self) -> float:
        """Normalised innovation squared of the last position fix (gated or not)."""
        return self._pos.nis

    @property
    def nis_attitude(self) -> float:
        """Normalised innovation squared of the last star-tracker fix (gated or not)."""
        return self._att.nis


_J = np.array([0.0, 1.0, 0.0])
_K = np.array([0.0, 0.0, 1.0])


def _finite3(a: Array) -> bool:
    return math.isfinite(float(a[0])) and math.isfinite(float(a[1])) and math.isfinite(float(a[2]))


def _fresh(valid: int, bit: int, t: int, now: int, last_tick: int, max_age: int) -> bool:
    """Sample at tick ``t`` usable at ``now``: flagged valid, newer than the last one used,
    not from the future and at most ``max_age`` ticks old."""
    if not valid & bit:
        return False
    return last_tick < t <= now and now - t <= max_age


def _rotate_T(q: Array, a: Array, out: Array) -> None:
    """``out = R(q)^T a`` in the homogeneous quadratic form of eq. 3.6a,
    ``(q4^2 - q.q) a + 2 (q.a) q + 2 q4 (q x a)``: equal to ``R_IB a`` for a unit ``q_BI``
    and the exact function whose derivative :func:`_d_RT_a_dq` is (also off the unit
    sphere, so the Jacobians of eqs. 8.19/8.25/8.26 are exact)."""
    q1, q2, q3, q4 = float(q[0]), float(q[1]), float(q[2]), float(q[3])
    a1, a2, a3 = float(a[0]), float(a[1]), float(a[2])
    s = q4 * q4 - (q1 * q1 + q2 * q2 + q3 * q3)
    d2 = 2.0 * (q1 * a1 + q2 * a2 + q3 * a3)
    t = 2.0 * q4
    out[0] = s * a1 + d2 * q1 + t * (q2 * a3 - q3 * a2)
    out[1] = s * a2 + d2 * q2 + t * (q3 * a1 - q1 * a3)
    out[2] = s * a3 + d2 * q3 + t * (q1 * a2 - q2 * a1)


def _d_RT_a_dq(q: Array, a: Array, scale: float, out: Array, row: int, col: int) -> None:
    """``out[row:row+3, col:col+4] = scale * d(R(q)^T a)/dq`` (3 x 4), Shuster q.

    ``R^T a = (q4^2 - q.q) a + 2 (q.a) q + 2 q4 (q x a)``, hence
    ``d/dq_vec = 2[(q.a) I + q a^T - a q^T - q4 [a x]]``, ``d/dq4 = 2 (q4 a + q x a)``.
    """
    q1, q2, q3, q4 = float(q[0]), float(q[1]), float(q[2]), float(q[3])
    a1, a2, a3 = float(a[0]), float(a[1]), float(a[2])
    qa = q1 * a1 + q2 * a2 + q3 * a3
    s = 2.0 * scale
    qv = (q1, q2, q3)
    av = (a1, a2, a3)
    # [a x] = [[0, -a3, a2], [a3, 0, -a1], [-a2, a1, 0]]
    ax = ((0.0, -a3, a2), (a3, 0.0, -a1), (-a2, a1, 0.0))
    for i in range(3):
        for j in range(3):
            v = qv[i] * av[j] - av[i] * qv[j] - q4 * ax[i][j]
            if i == j:
                v += qa
            out[row + i, col + j] = s * v
    # q x a
    cx = q2 * a3 - q3 * a2
    cy = q3 * a1 - q1 * a3
    cz = q1 * a2 - q2 * a1
    out[row, col + 3] = s * (q4 * a1 + cx)
    out[row + 1, col + 3] = s * (q4 * a2 + cy)
    out[row + 2, col + 3] = s * (q4 * a3 + cz)
