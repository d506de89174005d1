"""Mission scenarios: the reference mission of thesis ch. 2 as validated frozen dataclasses.

A scenario is a TOML file (the shipped reference: ``flightsw/mission/data/reference.toml``)
loaded by :func:`load_scenario`. Every key carries its unit in its name and its allowed
range in the schema below; bad input raises :class:`~flightsw.errors.ConfigError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

from flightsw.errors import ConfigError
from flightsw.mission.flightsw_config import FlightSwConfig
from flightsw.mission.schema import from_mapping, read_toml, spec

Vec3 = tuple[float, float, float]

REFERENCE_SCENARIO = "reference.toml"


@dataclass(frozen=True, kw_only=True)
class ScenarioInfo:
    name: str = spec(doc="short identifier")
    description: str = spec(default="", doc="free text")


@dataclass(frozen=True, kw_only=True)
class MoonConfig:
    """Moon constants. GM and the harmonic reference radius are GRGM1200A's header values."""

    gm_m3_s2: float = spec("m^3/s^2", lo=0.0, lo_open=True, doc="gravitational parameter")
    reference_radius_m: float = spec(
        "m", lo=1.0e6, hi=2.0e6, doc="spherical-harmonics reference radius R (eq. 3.23)"
    )
    surface_radius_m: float = spec(
        "m", lo=1.0e6, hi=2.0e6, doc="radius of the surface sphere that altitudes refer to"
    )
    sidereal_period_days: float = spec(
        "day", lo=1.0, hi=100.0, doc="rotation period about z_I (ch. 6: 27.321661)"
    )

    @property
    def rotation_rate_rad_s(self) -> float:
        """Sidereal spin rate omega_C [rad/s]."""
        return 2.0 * math.pi / (self.sidereal_period_days * 86400.0)


@dataclass(frozen=True, kw_only=True)
class EngineConfig:
    """The lumped main engine (thesis 2.4, Thrusters): throttleable, along +z_B."""

    thrust_min_N: float = spec("N", lo=0.0, lo_open=True, doc="lower thrust bound T_l")
    thrust_max_N: float = spec("N", lo=0.0, lo_open=True, doc="upper thrust bound")
    isp_s: float = spec("s", lo=0.0, lo_open=True, hi=1.0e4, doc="specific impulse")
    g0_m_s2: float = spec("m/s^2", lo=0.0, lo_open=True, doc="standard gravity for Isp (4.1 fn. 1)")
    guidance_fraction: float = spec(
        "",
        lo=0.0,
        lo_open=True,
        hi=1.0,
        doc="share of the maximum thrust given to guidance (7.2.1)",
    )

    def _check(self, path: str) -> None:
        if not self.thrust_min_N < self.thrust_max_N:
            raise ConfigError(
                f"thrust_min_N ({self.thrust_min_N:g} N) must be smaller than thrust_max_N "
                f"({self.thrust_max_N:g} N)",
                key=f"{path}.thrust_min_N",
            )
        if not self.thrust_min_N < self.guidance_fraction * self.thrust_max_N:
            raise ConfigError(
                "thrust_min_N must be below guidance_fraction * thrust_max_N "
                f"({self.guidance_fraction * self.thrust_max_N:g} N)",
                key=f"{path}.guidance_fraction",
            )


@dataclass(frozen=True, kw_only=True)
class RcsConfig:
    """RCS layout of Fig. 2.6: four groups of two thrusters on the top and bottom rims."""

    thruster_force_N: float = spec("N", lo=0.0, lo_open=True, doc="thrust of one RCS thruster")
    cant_angle_deg: float = spec(
        "deg", lo=0.0, lo_open=True, hi=90.0, hi_open=True, doc="angle to the top/bottom plane"
    )


@dataclass(frozen=True, kw_only=True)
class VehicleConfig:
    """ESA Lunar Lander model (thesis 2.4)."""

    dry_mass_kg: float = spec("kg", lo=0.0, lo_open=True, doc="mass without propellant")
    diameter_m: float = spec("m", lo=0.0, lo_open=True, doc="cylinder diameter")
    height_m: float = spec("m", lo=0.0, lo_open=True, doc="cylinder height h_s")
    tank_volume_m3: float = spec("m^3", lo=0.0, lo_open=True, doc="propellant column volume")
    propellant_density_kg_m3: float = spec("kg/m^3", lo=0.0, lo_open=True, doc="rho_p")
    propellant_mass_kg: float = spec("kg", lo=0.0, doc="propellant on board at PDI")
    engine: EngineConfig = spec()
    rcs: RcsConfig = spec()

    @property
    def tank_radius_m(self) -> float:
        """Radius r_t of the propellant column running the full height [m]."""
        return math.sqrt(self.tank_volume_m3 / (math.pi * self.height_m))

    @property
    def propellant_capacity_kg(self) -> float:
        """Propellant mass of a full tank [kg]."""
        return self.tank_volume_m3 * self.propellant_density_kg_m3

    @property
    def wet_mass_kg(self) -> float:
        """Mass at PDI [kg]."""
        return self.dry_mass_kg + self.propellant_mass_kg

    def _check(self, path: str) -> None:
        if 2.0 * self.tank_radius_m >= self.diameter_m:
            raise ConfigError(
                f"the tank ({self.tank_volume_m3:g} m^3) does not fit in the body; its diameter "
                f"must stay below diameter_m = {self.diameter_m:g} m",
                key=f"{path}.tank_volume_m3",
            )
        cap = self.propellant_capacity_kg
        if self.propellant_mass_kg > cap * (1.0 + 1e-12):
            raise ConfigError(
                f"{self.propellant_mass_kg:g} kg exceeds the tank capacity; "
                f"allowed [0, {cap:.6g}] kg",
                key=f"{path}.propellant_mass_kg",
            )


@dataclass(frozen=True, kw_only=True)
class LandingSiteConfig:
    lat_deg: float = spec("deg", lo=-90.0, hi=90.0, doc="latitude delta_L")
    lon_deg: float = spec("deg", lo=-360.0, hi=360.0, doc="longitude tau_L (east positive)")
    altitude_m: float = spec("m", lo=-2.0e4, hi=2.0e4, default=0.0, doc="above the surface sphere")
    approach_azimuth_deg: float = spec(
        "deg", lo=0.0, hi=360.0, hi_open=True, doc="ground-track heading at the site, from north"
    )


@dataclass(frozen=True, kw_only=True)
class PdiConfig:
    """Powered descent initiation at perilune of the descent orbit (thesis 2.4)."""

    perilune_altitude_m: float = spec("m", lo=0.0, lo_open=True, doc="PDI altitude")
    apolune_altitude_m: float = spec("m", lo=0.0, lo_open=True, doc="descent-orbit apolune")
    downrange_m: float = spec("m", lo=0.0, lo_open=True, doc="surface arc from PDI to the site")

    def _check(self, path: str) -> None:
        if self.apolune_altitude_m < self.perilune_altitude_m:
            raise ConfigError(
                "apolune_altitude_m must be at least perilune_altitude_m "
                f"({self.perilune_altitude_m:g} m)",
                key=f"{path}.apolune_altitude_m",
            )


@dataclass(frozen=True, kw_only=True)
class GateConfig:
    """A phase end state in the landing-site frame L and the phase duration."""

    r_L_m: Vec3 = spec("m", doc="position in L (x south, y east, z up)")
    v_L_m_s: Vec3 = spec("m/s", doc="velocity relative to the surface, in L")
    time_of_flight_s: float = spec("s", lo=0.0, lo_open=True, hi=1.0e4, doc="phase duration")


@dataclass(frozen=True, kw_only=True)
class DescentConfig:
    """Vertical open-loop descent from the terminal gate to touchdown (thesis 2.4)."""

    speed_m_s: float = spec("m/s", lo=0.0, lo_open=True, hi=10.0, doc="constant sink rate")


@dataclass(frozen=True, kw_only=True)
class RequirementsConfig:
    """Maximum errors at touchdown in L (Table 2.3)."""

    position_m: Vec3 = spec("m", lo=0.0, lo_open=True, doc="x, y, z")
    velocity_m_s: Vec3 = spec("m/s", lo=0.0, lo_open=True, doc="x, y, z")
    attitude_deg: Vec3 = spec("deg", lo=0.0, lo_open=True, doc="about x, y, z")
    rate_deg_s: Vec3 = spec("deg/s", lo=0.0, lo_open=True, doc="about x, y, z")


def _check_dt(dt_s: float, tf_s: float, key: str) -> None:
    n = tf_s / dt_s
    if abs(n - round(n)) > 1e-9 * max(1.0, n) or round(n) < 1:
        raise ConfigError(
            f"dt_s = {dt_s:g} s does not divide the phase duration {tf_s:g} s into an integer "
            "number of steps",
            key=key,
        )


@dataclass(frozen=True, kw_only=True)
class PhaseGuidanceConfig:
    """Guidance settings of one phase (thesis 4.4, 6)."""

    dt_s: float = spec(
        "s", lo=0.0, lo_open=True, hi=100.0, doc="node spacing; must divide the phase"
    )
    glide_slope_deg: float | None = spec(
        "deg",
        lo=0.0,
        lo_open=True,
        hi=90.0,
        hi_open=True,
        default=None,
        doc="glide-slope angle above the horizon (eq. 4.66); none = off",
    )
    pointing_max_deg: float | None = spec(
        "deg",
        lo=0.0,
        lo_open=True,
        hi=180.0,
        default=None,
        doc="thrust/sensor pointing margin theta (eq. 4.71); none = off",
    )
    sensor_offset_deg: float = spec(
        "deg", lo=0.0, hi=90.0, default=0.0, doc="sensor axis offset gamma from -z_B (eq. 4.73)"
    )
    cost_tolerance_m_s: float = spec(
        "m/s", lo=0.0, lo_open=True, default=1e-3, doc="stop when |change of cost| < this (4.2.3)"
    )
    max_passes: int = spec("", lo=1, hi=100, default=10, doc="iteration cap")
    pointing_start_deg: float = spec(
        "deg",
        lo=0.0,
        lo_open=True,
        hi=180.0,
        default=90.0,
        doc="loose pointing margin of the first constrained pass (4.2.2)",
    )
    pointing_steps: int = spec(
        "", lo=1, hi=20, default=3, doc="passes from the loose to the final margin (4.2.2)"
    )
    taylor_order: int | None = spec(
        "",
        lo=1,
        hi=12,
        default=None,
        doc="truncate eqs. 4.78/4.79 after dt^order (Table 4.6); none = exact expm",
    )


@dataclass(frozen=True, kw_only=True)
class GuidanceConfig:
    mbp: PhaseGuidanceConfig = spec()
    ap: PhaseGuidanceConfig = spec()


@dataclass(frozen=True, kw_only=True)
class TruthConfig:
    """Truth-model environment and time keeping (ground_sim only; thesis 3.5, 6, A.3)."""

    gravity_degree: int = spec(
        "",
        lo=0,
        hi=1200,
        default=100,
        doc="GRGM1200A degree and order (0 = point mass; ch. 6: 100 in the MBP)",
    )
    gravity_degree_ap: int | None = spec(
        "",
        lo=0,
        hi=1200,
        default=None,
        doc="degree from the approach gate on (ch. 6: 140); none = gravity_degree",
    )
    rotation: bool = spec(default=True, doc="the Moon rotates (I and C frames, 3.2/3.4)")
    third_bodies: tuple[str, ...] = spec(
        choices=("earth", "sun"), default=("earth", "sun"), doc="eq. 3.30 perturbers (DE421)"
    )
    epoch_utc: str = spec(
        default="2000-01-01T00:00:00", doc="UTC of PDI, ISO 8601 (ch. 6 uses Jan 1, 2000-2018)"
    )
    tick_rate_hz: int = spec(
        "Hz", lo=1, hi=100000, default=150, doc="tick rate every other rate divides (A.3)"
    )
    integrator_divisor: int = spec(
        "", lo=1, hi=100000, default=1, doc="ticks per RK4 step; must divide every sensor period"
    )

    def _check(self, path: str) -> None:
        import datetime as _dt

        text = self.epoch_utc.strip().removesuffix("Z")
        try:
            _dt.datetime.fromisoformat(text)
        except ValueError:
            raise ConfigError(
                f"{self.epoch_utc!r} is not an ISO 8601 UTC time like 2000-01-01T00:00:00",
                key=f"{path}.epoch_utc",
            ) from None
        if len(set(self.third_bodies)) != len(self.third_bodies):
            raise ConfigError("a body is listed twice", key=f"{path}.third_bodies")


@dataclass(frozen=True, kw_only=True)
class SensorsConfig:
    """Truth-side sensor models (thesis 8.1, eqs. 8.12/8.13, Tables 8.1-8.3).

    Noise defaults are Table 8.3 (the 8.4 runs); bias, scale-factor and misalignment
    sigmas default to 0 and Table 8.1 gives typical values (8.5 turns them on).
    """

    seed: int = spec("", lo=0, hi=2**63 - 1, default=0, doc="one seed for every sensor stream")
    imu_rate_hz: float = spec("Hz", lo=0.0, lo_open=True, default=50.0, doc="IMU rate (8.4)")
    accel_noise_m_s2: float = spec("m/s^2", lo=0.0, default=1e-3, doc="white noise 1-sigma")
    accel_bias_sigma_m_s2: float = spec(
        "m/s^2", lo=0.0, default=0.0, doc="per-flight bias 1-sigma (Table 8.1: 1e-4)"
    )
    accel_scale_sigma: float = spec("", lo=0.0, default=0.0, doc="s_x,y,z 1-sigma (8.1: 1e-3)")
    accel_misalignment_sigma: float = spec(
        "", lo=0.0, default=0.0, doc="m_xy.. 1-sigma (8.1: 1e-3)"
    )
    gyro_noise_rad_s: float = spec("rad/s", lo=0.0, default=2e-6, doc="white noise 1-sigma")
    gyro_bias_sigma_rad_s: float = spec(
        "rad/s", lo=0.0, default=0.0, doc="per-flight bias 1-sigma (Table 8.1: 5e-9)"
    )
    gyro_scale_sigma: float = spec("", lo=0.0, default=0.0, doc="s_p,q,r 1-sigma (8.1: 1e-4)")
    gyro_misalignment_sigma: float = spec("", lo=0.0, default=0.0, doc="m_pq.. 1-sigma (8.1: 1e-3)")
    star_tracker_rate_hz: float = spec("Hz", lo=0.0, lo_open=True, default=10.0, doc="rate")
    star_tracker_noise_rad: Vec3 = spec(
        "rad",
        lo=0.0,
        default=(1.7453292519943296e-05,) * 3,
        doc="about x, y, z of B, 1-sigma (Table 8.3: 0.001 deg)",
    )
    position_rate_hz: float = spec(
        "Hz", lo=0.0, lo_open=True, default=10.0, doc="visual navigation rate"
    )
    position_noise_mbp_m: float = spec("m", lo=0.0, default=100.0, doc="1-sigma per axis, MBP")
    position_noise_ap_m: float = spec("m", lo=0.0, default=0.4, doc="1-sigma per axis, AP")


@dataclass(frozen=True, kw_only=True)
class ActuatorsConfig:
    """Truth-side actuator models and errors (thesis 2.4, 7.3)."""

    engine_lag_s: float = spec(
        "s", lo=0.0, hi=10.0, default=0.0, doc="first-order thrust time constant; 0 = none"
    )
    rcs_torque_error: Vec3 = spec(
        "",
        lo=-0.5,
        hi=0.5,
        default=(0.0, 0.0, 0.0),
        doc="fractional torque error per axis (7.3: +-0.1)",
    )
    thrust_misalignment_deg: float = spec(
        "deg", lo=0.0, hi=10.0, default=0.0, doc="tilt of the thrust from +z_B (7.3: 0.4)"
    )
    thrust_misalignment_azimuth_deg: float = spec(
        "deg", lo=-360.0, hi=360.0, default=0.0, doc="direction of the tilt from +x_B"
    )
    mass_error_kg: float = spec(
        "kg",
        lo=-500.0,
        hi=500.0,
        default=0.0,
        doc="true dry mass minus the flight software's (7.3: +10)",
    )


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """A whole mission: Moon, vehicle, site, PDI, gates, descent, requirements, guidance."""

    scenario: ScenarioInfo = spec()
    moon: MoonConfig = spec()
    vehicle: VehicleConfig = spec()
    landing_site: LandingSiteConfig = spec()
    pdi: PdiConfig = spec()
    approach_gate: GateConfig = spec()
    terminal_gate: GateConfig = spec()
    descent: DescentConfig = spec()
    requirements: RequirementsConfig = spec()
    guidance: GuidanceConfig = spec()
    flightsw: FlightSwConfig = spec(
        default=FlightSwConfig(), doc="optional: flight-software rates and GNC tuning (ch. 7, 8)"
    )
    truth: TruthConfig = spec(default=TruthConfig(), doc="truth model (ground_sim)")
    sensors: SensorsConfig = spec(default=SensorsConfig(), doc="truth sensor models")
    actuators: ActuatorsConfig = spec(default=ActuatorsConfig(), doc="truth actuator models")

    def _check(self, path: str) -> None:
        _check_dt(self.guidance.mbp.dt_s, self.approach_gate.time_of_flight_s, "guidance.mbp.dt_s")
        _check_dt(self.guidance.ap.dt_s, self.terminal_gate.time_of_flight_s, "guidance.ap.dt_s")
        if self.terminal_gate.r_L_m[2] <= 0.0:
            raise ConfigError(
                "the terminal gate must be above the site (z > 0)", key="terminal_gate.r_L_m"
            )
        if self.terminal_gate.v_L_m_s[2] >= 0.0:
            raise ConfigError(
                "the terminal gate must descend (v_z < 0)", key="terminal_gate.v_L_m_s"
            )

    @property
    def total_time_of_flight_s(self) -> float:
        """PDI to TG [s] (712 s in the reference mission)."""
        return self.approach_gate.time_of_flight_s + self.terminal_gate.time_of_flight_s


def reference_scenario_path() -> Path:
    """Path of the shipped reference scenario (thesis ch. 2)."""
    return Path(str(files("flightsw.mission") / "data" / REFERENCE_SCENARIO))


def scenario_from_dict(data: dict, *, file: str | None = None) -> Scenario:
    """Validate a parsed TOML mapping into a :class:`Scenario`."""
    return from_mapping(Scenario, data, file=file)


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Load and validate a scenario TOML file (default: the shipped reference mission)."""
    p = reference_scenario_path() if path is None else Path(path)
    return scenario_from_dict(read_toml(p), file=str(p))
