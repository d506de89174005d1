"""The truth model the SIL closes the flight software around (issue 4; thesis 3, 7.3, 8.1, A).

Build it from a scenario, ``reset()`` it (PDI state, tick 0, first sensor frame), then per
integrator step pass the flight software's actuator command to :meth:`TruthModel.step`,
which holds it over the RK4 step, advances the integer tick and returns the sensor frame
of the new tick (each sensor present only on its own ticks)::

    truth = TruthModel(scenario)               # seed: scenario.sensors.seed, or seed=
    frame = truth.reset()
    cmd = ActuatorInput()
    while truth.tick < end_tick:
        cmd.thrust_N, cmd.torque_B_Nm[:] = ...  # from the flight software
        frame = truth.step(cmd)                 # frame.imu / .star_tracker / .position
    state = truth.state()                       # TruthState copy (r_I, v_I, q_BI, ...)

Frames: I (state), C (gravity field, rotating at omega_C when ``truth.rotation``), B (body).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from flightsw.errors import ConfigError
from flightsw.mission.geometry import site_frame
from flightsw.mission.scenario import Scenario
from flightsw.vehicle import MassModel
from ground_sim.actuators import ActuatorInput, MainEngine, RcsActuator
from ground_sim.dynamics import equations as eq
from ground_sim.dynamics.mass_table import MassPropertyTable
from ground_sim.dynamics.model import EnvironmentModel
from ground_sim.dynamics.state import MASS, OMEGA_B, Q_BI, R_I, STATE_SIZE, THRUST, V_I, TruthState
from ground_sim.environment.gravity_field import load_gravity_field
from ground_sim.environment.spherical_harmonics import SphericalHarmonicGravity
from ground_sim.environment.third_body import ThirdBodyTable
from ground_sim.initial_conditions import InitialState, pdi_initial_state
from ground_sim.integrator import Rk4Integrator
from ground_sim.sensors import (
    Imu,
    ImuSample,
    PositionSample,
    StarTracker,
    StarTrackerSample,
    VisualNavigation,
)
from ground_sim.timekeeping import parse_epoch_utc
from ground_sim.timekeeping.ticks import divisor

Array = NDArray[np.float64]

#: Extra ephemeris coverage after the terminal gate [s] (vertical descent and margin).
EPHEMERIS_MARGIN_S = 900.0


@dataclass(frozen=True)
class SensorFrame:
    """Sensor outputs due at ``tick`` (``None`` where a sensor does not sample then)."""

    tick: int
    t_s: float
    imu: ImuSample | None
    star_tracker: StarTrackerSample | None
    position: PositionSample | None


def build_environment(sc: Scenario, *, span_s: float | None = None) -> EnvironmentModel:
    """Gravity (``truth.gravity_degree``), rotation and DE421 third bodies of ``sc``."""
    cfg = sc.truth
    field = load_gravity_field(cfg.gravity_degree)
    if abs(field.radius_m - sc.moon.reference_radius_m) > 1e-9 * field.radius_m:
        raise ConfigError(
            f"{sc.moon.reference_radius_m:g} m differs from the {field.name} reference radius "
            f"{field.radius_m:g} m its coefficients belong to; allowed {field.radius_m:g} m",
            key="moon.reference_radius_m",
        )
    gravity = SphericalHarmonicGravity(field, cfg.gravity_degree, gm_m3_s2=sc.moon.gm_m3_s2)
    gravity_ap = None
    if cfg.gravity_degree_ap is not None and cfg.gravity_degree_ap != cfg.gravity_degree:
        field_ap = load_gravity_field(cfg.gravity_degree_ap)
        gravity_ap = SphericalHarmonicGravity(
            field_ap, cfg.gravity_degree_ap, gm_m3_s2=sc.moon.gm_m3_s2
        )
    omega = sc.moon.rotation_rate_rad_s if cfg.rotation else 0.0
    table = None
    if cfg.third_bodies:
        epoch = parse_epoch_utc(cfg.epoch_utc)
        span = sc.total_time_of_flight_s + EPHEMERIS_MARGIN_S if span_s is None else span_s
        table = ThirdBodyTable.build(epoch, span, tuple(cfg.third_bodies))
    return EnvironmentModel(gravity, omega, table, gravity_ap)


class TruthModel:
    """6-DOF truth model: environment, vehicle dynamics, actuators, sensors, RK4 on ticks."""

    def __init__(
        self,
        sc: Scenario,
        *,
        seed: int | None = None,
        initial: InitialState | None = None,
        environment: EnvironmentModel | None = None,
    ) -> None:
        self.scenario = sc
        cfg = sc.truth
        self.tick_rate_hz = int(cfg.tick_rate_hz)
        self.step_ticks = int(cfg.integrator_divisor)
        self.imu_div = divisor(self.tick_rate_hz, sc.sensors.imu_rate_hz, "sensors.imu_rate_hz")
        self.st_div = divisor(
            self.tick_rate_hz, sc.sensors.star_tracker_rate_hz, "sensors.star_tracker_rate_hz"
        )
        self.pos_div = divisor(
            self.tick_rate_hz, sc.sensors.position_rate_hz, "sensors.position_rate_hz"
        )
        for name, d in (
            ("imu", self.imu_div),
            ("star tracker", self.st_div),
            ("position", self.pos_div),
        ):
            if d % self.step_ticks:
                raise ConfigError(
                    f"{self.step_ticks} ticks per RK4 step do not divide the {name} period of "
                    f"{d} ticks; allowed: a divisor of {d}",
                    key="truth.integrator_divisor",
                )
        ap_tick = sc.approach_gate.time_of_flight_s * self.tick_rate_hz
        if abs(ap_tick - round(ap_tick)) > 1e-6 or round(ap_tick) % self.step_ticks:
            raise ConfigError(
                "the approach-gate time is not on the RK4 step grid; allowed: a tick rate and "
                "integrator divisor that land on it",
                key="truth.tick_rate_hz",
            )
        self.env = build_environment(sc) if environment is None else environment
        self.integrator = Rk4Integrator(self.env, self.tick_rate_hz, self.step_ticks)
        # the true vehicle: heavier by the mass error (7.3); the flight software keeps sc.vehicle
        self.vehicle = dataclasses.replace(
            sc.vehicle, dry_mass_kg=sc.vehicle.dry_mass_kg + sc.actuators.mass_error_kg
        )
        self.mass_model = MassModel(self.vehicle)
        self.mass_table = MassPropertyTable(self.mass_model)
        self.site = site_frame(sc, rotation=cfg.rotation)
        self.engine = MainEngine(sc.vehicle.engine, sc.actuators)
        self.rcs = RcsActuator(sc.vehicle, sc.actuators)
        self.seed = int(sc.sensors.seed if seed is None else seed)
        self._initial = pdi_initial_state(sc) if initial is None else initial
        self._ap_tick = round(ap_tick)
        self._torque = np.zeros(3)
        self._f_B = np.zeros(3)
        self.frame: SensorFrame | None = None
        self.reset()

    # ------------------------------------------------------------------ state
    @property
    def tick(self) -> int:
        """Current integer tick."""
        return self.integrator.tick

    @property
    def t_s(self) -> float:
        """Current time since PDI [s] (``tick / tick_rate_hz``)."""
        return self.integrator.t_s

    def state(self) -> TruthState:
        """A copy of the true state at the current tick."""
        return TruthState.from_vector(self.tick, self.t_s, self.integrator.y)

    def state_L(self) -> tuple[Array, Array]:
        """Position [m] and surface-relative velocity [m/s] in the landing-site frame L."""
        y = self.integrator.y
        return self.site.state_L_from_I(y[R_I], y[V_I], self.t_s)

    @property
    def y(self) -> Array:
        """The live 15-element state vector (read-only use, see dynamics.state)."""
        return self.integrator.y

    @property
    def dry_mass_kg(self) -> float:
        """True dry mass [kg]."""
        return self.vehicle.dry_mass_kg

    def reset(self, seed: int | None = None) -> SensorFrame:
        """Back to PDI at tick 0 with fresh sensor streams (from ``seed`` if given, else the
        model's seed); returns the tick-0 frame."""
        if seed is not None:
            self.seed = int(seed)
        ic = self._initial
        y = np.zeros(STATE_SIZE)
        y[R_I] = ic.r_I_m
        y[V_I] = ic.v_I_m_s
        y[Q_BI] = ic.q_BI
        y[OMEGA_B] = ic.omega_B_rad_s
        y[MASS] = ic.mass_kg
        y[THRUST] = 0.0
        self.integrator.set_state(y, 0)
        self.integrator.use_approach_gravity(False)
        self.imu = Imu(self.scenario.sensors, self.seed)
        self.star_tracker = StarTracker(self.scenario.sensors, self.seed)
        self.visual_nav = VisualNavigation(self.scenario.sensors, self.seed, self._ap_tick)
        self._fill_constant_held()
        self._set_command(0.0, np.zeros(3))
        self.integrator.hold_mass_properties(self.mass_table)
        self.frame = self._sample()
        return self.frame

    # ------------------------------------------------------------------ stepping
    def _fill_constant_held(self) -> None:
        held = self.integrator.held
        held[eq.H_DIR : eq.H_DIR + 3] = self.engine.direction_B
        held[eq.H_INV_VE] = self.engine.inv_exhaust_velocity_s_m
        held[eq.H_DRY_MASS] = self.vehicle.dry_mass_kg
        held[eq.H_LAG] = self.engine.lag_s
        held[eq.H_OMEGA_MOON] = self.env.omega_moon_rad_s

    def _set_command(self, thrust_cmd_N: float, torque_cmd_B_Nm: Array) -> None:
        """Held command of the next steps (after the engine and RCS models). The mass
        properties are refreshed by the compiled loop before every step."""
        held = self.integrator.held
        held[eq.H_THRUST_CMD] = self.engine.limit(float(thrust_cmd_N))
        tq = self.rcs.apply(torque_cmd_B_Nm, self._torque)
        held[eq.H_TORQUE] = tq[0]
        held[eq.H_TORQUE + 1] = tq[1]
        held[eq.H_TORQUE + 2] = tq[2]

    def _next_stop_tick(self) -> int:
        """Next tick where a sensor samples or the approach phase starts."""
        k = self.tick
        nxt = min(k + d - k % d for d in (self.imu_div, self.st_div, self.pos_div))
        if k < self._ap_tick < nxt:
            nxt = self._ap_tick
        return nxt

    def step(self, command: ActuatorInput) -> SensorFrame:
        """Hold ``command`` over one RK4 step, advance the tick, return the new sensor frame."""
        self._check_span(self.step_ticks)
        self._set_command(command.thrust_N, command.torque_B_Nm)
        self.integrator.use_approach_gravity(self.tick >= self._ap_tick)
        self.integrator.propagate(1, self.mass_table)
        self.frame = self._sample()
        return self.frame

    def advance(self, command: ActuatorInput, n_steps: int) -> list[SensorFrame]:
        """Hold ``command`` over ``n_steps`` RK4 steps (one compiled loop between sensor
        ticks); returns the frames of every tick on which a sensor sampled, in order.

        Bit-identical to ``n_steps`` calls of :meth:`step` with the same command.
        """
        self._check_span(n_steps * self.step_ticks)
        self._set_command(command.thrust_N, command.torque_B_Nm)
        end = self.tick + n_steps * self.step_ticks
        frames: list[SensorFrame] = []
        while self.tick < end:
            stop = min(self._next_stop_tick(), end)
            self.integrator.use_approach_gravity(self.tick >= self._ap_tick)
            self.integrator.propagate((stop - self.tick) // self.step_ticks, self.mass_table)
            self.frame = self._sample()
            if self.frame.imu or self.frame.star_tracker or self.frame.position:
                frames.append(self.frame)
        return frames

    def _check_span(self, ticks: int) -> None:
        t_end = (self.tick + ticks) / self.tick_rate_hz
        if t_end > self.env.ephemeris_span_s:
            raise RuntimeError(
                f"t = {t_end:g} s is beyond the third-body table ({self.env.ephemeris_span_s:g} s)"
            )

    def specific_force_B(self, out: Array | None = None) -> Array:
        """True non-gravitational acceleration in B [m/s^2]: thrust / mass (held thrust)."""
        y = self.integrator.y
        T = y[THRUST] if y[MASS] > self.vehicle.dry_mass_kg else 0.0
        f = self._f_B if out is None else out
        f[:] = self.engine.direction_B * (T / y[MASS])
        return f

    def _sample(self) -> SensorFrame:
        k = self.tick
        t = self.t_s
        y = self.integrator.y
        imu = st = pos = None
        if k % self.imu_div == 0:
            imu = self.imu.measure(k, t, self.specific_force_B().copy(), y[OMEGA_B].copy())
        if k % self.st_div == 0:
            st = self.star_tracker.measure(k, t, y[Q_BI].copy())
        if k % self.pos_div == 0:
            pos = self.visual_nav.measure(k, t, y[R_I].copy())
        return SensorFrame(tick=k, t_s=t, imu=imu, star_tracker=st, position=pos)

    # ------------------------------------------------------------------ helpers
    def run_open_loop(
        self, n_steps: int, thrust_N: float, torque_B_Nm: Array | None = None
    ) -> TruthState:
        """Step ``n_steps`` with a constant command (benchmarks, tests); returns the end state."""
        cmd = ActuatorInput(
            thrust_N=thrust_N, torque_B_Nm=np.zeros(3) if torque_B_Nm is None else torque_B_Nm
        )
        self.advance(cmd, n_steps)
        return self.state()


def ticks_of(seconds: float, tick_rate_hz: int) -> int:
    """Integer ticks of a duration that lies on the tick grid."""
    n = seconds * tick_rate_hz
    if abs(n - round(n)) > 1e-6:
        raise ConfigError(f"{seconds:g} s is not on the 1/{tick_rate_hz} s grid", key="time")
    return round(n)


__all__ = ["SensorFrame", "TruthModel", "build_environment", "ticks_of"]
