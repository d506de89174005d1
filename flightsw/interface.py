"""Fixed-layout records between the truth model and the flight software (design.md, Fig. A.2).

``ground_sim --SensorPacket--> flightsw --ActuatorCommand--> ground_sim``.

Each record is one numpy structured array element (dtype below, C-aligned, so its byte
layout is fixed and documented by ``dtype.fields``) wrapped by a slotted class whose
attributes are *views* made once at construction. Writers fill the views in place
(``pkt.imu_omega_B_rad_s[:] = w``); nothing is allocated per step. Units and frames are in
the field names; every record carries an integer tick stamp (the scheduler clock).

Validity is a bit mask (``valid``): a sensor whose bit is clear is ignored. A set bit is
not trusted blindly: navigation still rejects non-finite, stale or non-unit data and
reports why in its flags (:mod:`flightsw.navigation.ekf`).
"""

from __future__ import annotations

import enum

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


class SensorValid(enum.IntFlag):
    """Bits of :attr:`SensorPacket.valid`: which measurements the packet carries."""

    NONE = 0
    IMU = 1  #: specific force and body rate (50 Hz, Table 8.1)
    STAR_TRACKER = 2  #: attitude quaternion q_BI (10 Hz, Table 8.2)
    VISUAL_NAV = 4  #: position r_I (10 Hz, 8.1 Visual Navigation)


#: SensorPacket layout. ``tick``: packet time stamp [tick]; ``*_tick``: sample time of each
#: sensor [tick]; ``imu_f_B_m_s2``: specific force (non-gravitational acceleration) in B
#: [m/s^2]; ``imu_omega_B_rad_s``: body rate w.r.t. I, in B [rad/s]; ``star_q_BI``: measured
#: attitude (Shuster, scalar last); ``vnav_r_I_m``: measured position in I [m].
SENSOR_PACKET_DTYPE = np.dtype(
    [
        ("tick", "<i8"),
        ("valid", "<u4"),
        ("imu_tick", "<i8"),
        ("imu_f_B_m_s2", "<f8", (3,)),
        ("imu_omega_B_rad_s", "<f8", (3,)),
        ("star_tick", "<i8"),
        ("star_q_BI", "<f8", (4,)),
        ("vnav_tick", "<i8"),
        ("vnav_r_I_m", "<f8", (3,)),
    ],
    align=True,
)


class CommandFlags(enum.IntFlag):
    """Bits of :attr:`ActuatorCommand.flags`."""

    NONE = 0
    ENGINE_ON = 1  #: fire the main engine at ``thrust_N``
    ATTITUDE_VALID = 2  #: ``q_BI_cmd`` holds a commanded attitude
    RCS_ON = 4  #: apply ``torque_B_Nm``
    THRUST_SATURATED = 8  #: the tracker's demand was clamped to the engine limits
    TORQUE_SATURATED = 16  #: the attitude torque was scaled to the RCS capacity


#: ActuatorCommand layout. ``tick``: command time stamp [tick]; ``mode``: flight mode
#: code; ``flags``: :class:`CommandFlags`; ``thrust_N``: main-engine thrust magnitude along
#: +z_B [N]; ``throttle``: thrust_N / thrust_max_N [-]; ``q_BI_cmd``: commanded attitude;
#: ``torque_B_Nm``: RCS torque about the centre of mass, in B [N m];
#: ``accel_cmd_I_m_s2``: the commanded specific thrust u0 + du (eq. 7.20) in I [m/s^2].
ACTUATOR_COMMAND_DTYPE = np.dtype(
    [
        ("tick", "<i8"),
        ("mode", "<u4"),
        ("flags", "<u4"),
        ("thrust_N", "<f8"),
        ("throttle", "<f8"),
        ("q_BI_cmd", "<f8", (4,)),
        ("torque_B_Nm", "<f8", (3,)),
        ("accel_cmd_I_m_s2", "<f8", (3,)),
    ],
    align=True,
)


class SensorPacket:
    """One sensor sample set (see :data:`SENSOR_PACKET_DTYPE`), over a preallocated record.

    Attributes are in-place views into :attr:`record`; scalar fields are read and written
    through properties (``pkt.tick = 5``).
    """

    __slots__ = (
        "_imu_tick",
        "_star_tick",
        "_tick",
        "_valid",
        "_vnav_tick",
        "imu_f_B_m_s2",
        "imu_omega_B_rad_s",
        "record",
        "star_q_BI",
        "vnav_r_I_m",
    )

    def __init__(self) -> None:
        self.record = np.zeros((), dtype=SENSOR_PACKET_DTYPE)
        r = self.record
        self._tick = r["tick"]
        self._valid = r["valid"]
        self._imu_tick = r["imu_tick"]
        self._star_tick = r["star_tick"]
        self._vnav_tick = r["vnav_tick"]
        self.imu_f_B_m_s2: Array = r["imu_f_B_m_s2"]
        self.imu_omega_B_rad_s: Array = r["imu_omega_B_rad_s"]
        self.star_q_BI: Array = r["star_q_BI"]
        self.vnav_r_I_m: Array = r["vnav_r_I_m"]
        self.star_q_BI[3] = 1.0

    tick = property(lambda s: int(s._tick), lambda s, v: s._tick.fill(v), doc="packet tick")
    valid = property(
        lambda s: int(s._valid), lambda s, v: s._valid.fill(int(v)), doc="SensorValid bits"
    )
    imu_tick = property(lambda s: int(s._imu_tick), lambda s, v: s._imu_tick.fill(v))
    star_tick = property(lambda s: int(s._star_tick), lambda s, v: s._star_tick.fill(v))
    vnav_tick = property(lambda s: int(s._vnav_tick), lambda s, v: s._vnav_tick.fill(v))

    def has(self, bit: SensorValid) -> bool:
        """True when the packet claims to carry measurement ``bit``."""
        return bool(int(self._valid) & bit)


class ActuatorCommand:
    """One actuator command (see :data:`ACTUATOR_COMMAND_DTYPE`) over a preallocated record."""

    __slots__ = (
        "_flags",
        "_mode",
        "_throttle",
        "_thrust",
        "_tick",
        "accel_cmd_I_m_s2",
        "q_BI_cmd",
        "record",
        "torque_B_Nm",
    )

    def __init__(self) -> None:
        self.record = np.zeros((), dtype=ACTUATOR_COMMAND_DTYPE)
        r = self.record
        self._tick = r["tick"]
        self._mode = r["mode"]
        self._flags = r["flags"]
        self._thrust = r["thrust_N"]
        self._throttle = r["throttle"]
        self.q_BI_cmd: Array = r["q_BI_cmd"]
        self.torque_B_Nm: Array = r["torque_B_Nm"]
        self.accel_cmd_I_m_s2: Array = r["accel_cmd_I_m_s2"]
        self.q_BI_cmd[3] = 1.0

    tick = property(lambda s: int(s._tick), lambda s, v: s._tick.fill(v), doc="command tick")
    mode = property(lambda s: int(s._mode), lambda s, v: s._mode.fill(int(v)), doc="mode code")
    flags = property(
        lambda s: int(s._flags), lambda s, v: s._flags.fill(int(v)), doc="CommandFlags bits"
    )
    thrust_N = property(
        lambda s: float(s._thrust), lambda s, v: s._thrust.fill(v), doc="thrust along +z_B [N]"
    )
    throttle = property(
        lambda s: float(s._throttle), lambda s, v: s._throttle.fill(v), doc="thrust / max [-]"
    )


#: One telemetry row: the estimate, its covariance diagonal and the loop's health.
#: ``nav_flags``: :class:`flightsw.navigation.NavFlags` of the last update;
#: ``guidance_status``: the guidance SolveStatus code (255 = none yet); ``mode_flags``:
#: :class:`flightsw.control.ModeFlags`; ``mass_kg``: on-board mass book-keeping; timing in
#: seconds.
TELEMETRY_DTYPE = np.dtype(
    [
        ("tick", "<i8"),
        ("mode", "<u4"),
        ("nav_flags", "<u4"),
        ("guidance_status", "<u4"),
        ("r_I_m", "<f8", (3,)),
        ("v_I_m_s", "<f8", (3,)),
        ("q_BI", "<f8", (4,)),
        ("p_diag", "<f8", (10,)),
        ("mode_flags", "<u4"),
        ("mass_kg", "<f8"),
        ("thrust_N", "<f8"),
        ("q_BI_cmd", "<f8", (4,)),
        ("torque_B_Nm", "<f8", (3,)),
        ("cycle_slips", "<i8"),
        ("worst_step_time_s", "<f8"),
    ],
    align=True,
)


class TelemetryRing:
    """Preallocated ring of :data:`TELEMETRY_DTYPE` rows: ``latest`` always holds the last
    row; :meth:`commit` copies it into the ring (oldest overwritten). ``count`` rows were
    committed in total; :meth:`ordered_rows` returns the kept rows oldest first (a copy, for
    ground use only)."""

    __slots__ = ("capacity", "count", "latest", "rows")

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError("capacity must be >= 1")
        self.capacity = int(capacity)
        self.rows = np.zeros(self.capacity, dtype=TELEMETRY_DTYPE)
        self.latest = np.zeros((), dtype=TELEMETRY_DTYPE)
        self.count = 0

    def commit(self) -> None:
        """Copy ``latest`` into the next ring slot (no allocation)."""
        self.rows[self.count % self.capacity] = self.latest
        self.count += 1

    def ordered_rows(self) -> np.ndarray:
        """Kept rows, oldest first (allocates: not for a flight step)."""
        if self.count <= self.capacity:
            return self.rows[: self.count].copy()
        i = self.count % self.capacity
        return np.concatenate((self.rows[i:], self.rows[:i]))
