"""The software-in-the-loop flight: truth model <-> flight software, PDI to touchdown.

Thesis Fig. A.2: the truth (spacecraft, environment, sensors, actuators, RK4) and the
flight software (navigation, guidance, control) exchange one
:class:`~flightsw.interface.SensorPacket` and one
:class:`~flightsw.interface.ActuatorCommand` per flight tick. Sequence per tick ``k``::

    packet(k)  <- held sensor samples of truth tick k        (PacketBridge)
    [ideal]    true state of tick k -> fsw.ideal_state
    cmd(k)     <- fsw.step(packet(k))
    truth      <- one RK4 step [k, k+1) with cmd(k) held     (CommandBridge)

Closed loop (default) or open loop (``open_loop=True``, thesis ch. 6): the guidance
controls ``tau_k`` are executed as planned, thrust ``m(t) |tau_k|`` (mid-tick mass) along
``tau_k`` with the
attitude set perfectly each tick (no tracker, no attitude dynamics); the AP is re-planned
at the AG from the true state. Open loop stops at the TG.

Recorded at the tracker rate (10 Hz) into :class:`FlightRecord` (see
:data:`ground_sim.report.timeseries.COLUMNS` for names and units); the gate states (AG,
TG) and the touchdown state (first truth tick with the site-frame height ``z_L <= 0``) are
kept exactly.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from flightsw.attitude import quat_from_dcm
from flightsw.attitude.quaternion import dcm_from_quat, quat_continuous, quat_error
from flightsw.control.guidance_plan import PlanFrame
from flightsw.control.modes import FlightMode
from flightsw.control.reference import reference_state
from flightsw.errors import ConfigError
from flightsw.flight_software import FlightSoftware, FlightSoftwareConfig, InitialEstimate
from flightsw.mission.geometry import pdi_state_I, site_frame
from flightsw.mission.scenario import Scenario
from ground_sim.actuators import MainEngine
from ground_sim.dynamics.state import MASS, OMEGA_B, Q_BI, R_I, THRUST, V_I
from ground_sim.initial_conditions import InitialState, retrograde_attitude
from ground_sim.sil.bridge import CommandBridge, PacketBridge, tick_ratio
from ground_sim.truth_model import TruthModel

Array = NDArray[np.float64]

#: Extra flight time after the nominal touchdown before a flight is declared lost [s].
TOUCHDOWN_TIMEOUT_S = 30.0


@dataclass(frozen=True)
class SilOptions:
    """What to fly. ``navigation``: ``"ekf"`` or ``"ideal"``; ``solver``: guidance backend;
    ``open_loop``: ch. 6 open-loop execution of the guidance controls;
    ``rotation_correction``: MBP aims at the moving AG (ch. 6); ``mbp_dt_s``/``ap_dt_s``:
    guidance node spacing override [s]; ``seed``: sensor noise seed (None: scenario's);
    ``stop_tick``: end the flight early at this truth tick (tests);
    ``clamp_open_loop_thrust``: in open loop, pass the planned thrust through the real
    engine's throttle limits (default off: ch. 6 executes the controls exactly as planned;
    the convexified lower thrust bound of eq. 4.19 lets a plan ask for up to ~0.1 % less
    than 416.5 N on its minimum-thrust arcs, which the engine model would clip)."""

    navigation: str = "ekf"
    solver: str = "ecos"
    open_loop: bool = False
    rotation_correction: bool = True
    mbp_dt_s: float | None = None
    ap_dt_s: float | None = None
    seed: int | None = None
    stop_tick: int | None = None
    clamp_open_loop_thrust: bool = False


@dataclass
class GateState:
    """Truth at a gate or at touchdown: tick, L-frame position [m] and surface-relative
    velocity [m/s], inertial state, attitude, body rate [rad/s], mass [kg]."""

    tick: int
    t_s: float
    r_L_m: Array
    v_L_m_s: Array
    r_I_m: Array
    v_I_m_s: Array
    q_BI: Array
    omega_B_rad_s: Array
    mass_kg: float
    q_BI_cmd: Array


@dataclass
class FlightRecord:
    """Everything a flight produced (ground side; allocates freely)."""

    scenario: Scenario
    options: SilOptions
    columns: dict[str, Array]
    gates: dict[str, GateState]
    guidance_solves: list[dict]
    mode_ticks: dict[str, int]
    mode_flags: int
    initial_mass_kg: float
    delta_v_m_s: float
    control_effort_Nms: float
    planned_propellant_kg: float
    wall_time_s: float
    build_time_s: float
    loop_time_s: float
    ticks: int
    tick_rate_hz: int
    ag_tick: int
    tg_tick: int
    touchdown: bool
    cycle_slips: int
    worst_step_time_s: float
    info: dict = field(default_factory=dict)


def scenario_with(
    sc: Scenario,
    *,
    gravity_degree: int | None = None,
    rotation: bool | None = None,
    third_bodies: bool | None = None,
    seed: int | None = None,
) -> Scenario:
    """The scenario with the truth overrides of ``pinpoint fly`` (validated ranges)."""
    truth = sc.truth
    if gravity_degree is not None:
        if not 0 <= gravity_degree <= 1200:
            raise ConfigError(f"{gravity_degree}; allowed [0, 1200]", key="--gravity-degree")
        truth = dataclasses.replace(truth, gravity_degree=gravity_degree, gravity_degree_ap=None)
    if rotation is not None:
        truth = dataclasses.replace(truth, rotation=rotation)
    if third_bodies is not None:
        truth = dataclasses.replace(truth, third_bodies=("earth", "sun") if third_bodies else ())
    sensors = sc.sensors
    if seed is not None:
        if not 0 <= seed < 2**63:
            raise ConfigError(f"{seed}; allowed [0, 2^63)", key="--seed")
        sensors = dataclasses.replace(sensors, seed=seed)
    return dataclasses.replace(sc, truth=truth, sensors=sensors)


class _Recorder:
    """Preallocated 10 Hz columns."""

    NAMES = (
        "t_s",
        "mode",
        "r_L_x_m",
        "r_L_y_m",
        "r_L_z_m",
        "v_L_x_m_s",
        "v_L_y_m_s",
        "v_L_z_m_s",
        "ref_r_L_x_m",
        "ref_r_L_y_m",
        "ref_r_L_z_m",
        "ref_v_L_x_m_s",
        "ref_v_L_y_m_s",
        "ref_v_L_z_m_s",
        "est_err_x_m",
        "est_err_y_m",
        "est_err_z_m",
        "est_err_vx_m_s",
        "est_err_vy_m_s",
        "est_err_vz_m_s",
        "sigma_x_m",
        "sigma_y_m",
        "sigma_z_m",
        "sigma_vx_m_s",
        "sigma_vy_m_s",
        "sigma_vz_m_s",
        "att_est_err_deg",
        "thrust_cmd_N",
        "thrust_true_N",
        "throttle",
        "thrust_dir_L_x",
        "thrust_dir_L_y",
        "thrust_dir_L_z",
        "cmd_dir_L_x",
        "cmd_dir_L_y",
        "cmd_dir_L_z",
        "att_err_deg",
        "torque_x_Nm",
        "torque_y_Nm",
        "torque_z_Nm",
        "omega_x_deg_s",
        "omega_y_deg_s",
        "omega_z_deg_s",
        "mass_true_kg",
        "mass_fsw_kg",
    )

    def __init__(self, n: int) -> None:
        self.data = np.full((n, len(self.NAMES)), np.nan)
        self.n = 0
        self.idx = {k: i for i, k in enumerate(self.NAMES)}

    def row(self) -> Array:
        r = self.data[self.n]
        self.n += 1
        return r

    def columns(self) -> dict[str, Array]:
        d = self.data[: self.n]
        return {k: d[:, i].copy() for i, k in enumerate(self.NAMES)}


def _attitude_along(z_I: Array, roll_ref_I: Array, q_prev: Array) -> Array:
    """q_BI with +z_B along ``z_I`` and y_B the projection of ``roll_ref_I`` (7.2.1)."""
    z = z_I / np.linalg.norm(z_I)
    y = roll_ref_I - np.dot(roll_ref_I, z) * z
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    q = quat_from_dcm(np.vstack([x, y, z]))
    return quat_continuous(q, q_prev)


def angle_deg(q_a: Array, q_b: Array) -> float:
    """Rotation angle between two attitudes [deg]."""
    e = quat_error(q_a, q_b)
    return math.degrees(2.0 * math.atan2(float(np.linalg.norm(e[:3])), abs(float(e[3]))))


def fly(
    sc: Scenario,
    options: SilOptions = SilOptions(),
    *,
    progress: Callable[[int], None] | None = None,
) -> FlightRecord:
    """Fly ``sc`` PDI -> touchdown (or TG in open loop); ``progress(ticks_done)`` is called
    about once per simulated second. Returns the :class:`FlightRecord`."""
    wall0 = time.perf_counter()
    if options.seed is not None:
        sc = scenario_with(sc, seed=options.seed)
    cfg = FlightSoftwareConfig(
        sc,
        navigation="ideal" if options.open_loop else options.navigation,
        solver=options.solver,
        rotation=sc.truth.rotation,
        rotation_correction=options.rotation_correction,
        mbp_dt_s=options.mbp_dt_s,
        ap_dt_s=options.ap_dt_s,
        replan_ap=True,
    )
    fsw = FlightSoftware(cfg)
    p = tick_ratio(int(sc.truth.tick_rate_hz), fsw.tick_rate_hz)
    if sc.truth.integrator_divisor != 1:
        raise ConfigError(
            "the SIL steps the truth one RK4 step per truth tick; allowed integrator_divisor = 1",
            key="truth.integrator_divisor",
        )
    r0, v0 = pdi_state_I(sc)
    m0 = sc.vehicle.wet_mass_kg  # on-board knowledge; the truth adds actuators.mass_error_kg
    q_retro = retrograde_attitude(r0, v0)
    fsw.reset(InitialEstimate(r0, v0, q_retro, m0))
    q0 = fsw.initial_attitude_cmd.copy() if fsw.loop.plan.valid else q_retro
    truth = TruthModel(
        sc,
        initial=InitialState(
            r_I_m=r0,
            v_I_m_s=v0,
            q_BI=q0,
            omega_B_rad_s=np.zeros(3),
            mass_kg=m0 + sc.actuators.mass_error_kg,
        ),
    )
    fsw.reset(InitialEstimate(r0, v0, q0, m0))
    t_min_N = float(sc.vehicle.engine.thrust_min_N)
    if options.open_loop and not options.clamp_open_loop_thrust:
        # execute the plan as planned (ch. 6): widen only the lower throttle limit
        wide = dataclasses.replace(sc.vehicle.engine, thrust_min_N=0.5 * t_min_N)
        truth.engine = MainEngine(wide, sc.actuators)
    below_min = 0
    build_s = time.perf_counter() - wall0

    site = site_frame(sc, rotation=sc.truth.rotation)
    rate = fsw.tick_rate_hz
    ag_tick, tg_tick = fsw.ag_tick, fsw.tg_tick
    descent_s = sc.terminal_gate.r_L_m[2] / sc.descent.speed_m_s
    end_tick = (
        tg_tick if options.open_loop else tg_tick + round((descent_s + TOUCHDOWN_TIMEOUT_S) * rate)
    )
    if options.stop_tick is not None:
        end_tick = min(end_tick, int(options.stop_tick))
    trk_div = fsw.scenario.flightsw.divisor("tracker")
    rec = _Recorder(end_tick // trk_div + 2)
    ix = rec.idx
    bridge = PacketBridge(p)
    cmds = CommandBridge()
    frame = truth.frame
    y = truth.y
    loop = fsw.loop
    gates: dict[str, GateState] = {}
    dv = 0.0
    effort = 0.0
    r_ref, v_ref = np.zeros(3), np.zeros(3)
    q_att = q0.copy()
    roll_ref = np.cross(r0, v0)
    open_plan = loop.plan
    touchdown = False
    inv_rate = 1.0 / (rate * p)
    t_loop0 = time.perf_counter()
    k = 0
    cmd = loop.command

    def gate(name: str, q_cmd: Array) -> None:
        t = truth.tick / truth.tick_rate_hz
        r_L, v_L = site.state_L_from_I(y[R_I], y[V_I], t)
        gates[name] = GateState(
            tick=truth.tick,
            t_s=t,
            r_L_m=r_L,
            v_L_m_s=v_L,
            r_I_m=y[R_I].copy(),
            v_I_m_s=y[V_I].copy(),
            q_BI=y[Q_BI].copy(),
            omega_B_rad_s=y[OMEGA_B].copy(),
            mass_kg=float(y[MASS]),
            q_BI_cmd=np.array(q_cmd, dtype=float),
        )

    while k < end_tick:
        bridge.absorb(frame)
        pkt = bridge.packet_at(k)
        if options.open_loop:
            thrust, q_cmd = _open_loop_command(fsw, open_plan, k, y, roll_ref, q_att, site)
            q_att[:] = q_cmd
            if k == ag_tick:
                gate("ag", q_att)
                plan_ap = fsw.plan_ap_from(y[R_I], y[V_I], float(y[MASS]), k)
                if plan_ap is None:
                    break
                open_plan = plan_ap
                thrust, q_cmd = _open_loop_command(fsw, open_plan, k, y, roll_ref, q_att, site)
                q_att[:] = q_cmd
            if 0.0 < thrust < t_min_N:
                below_min += 1
            y[Q_BI] = q_att  # perfect attitude (ch. 6)
            y[OMEGA_B] = 0.0
            cmds.input.thrust_N = thrust
            cmds.input.torque_B_Nm[:] = 0.0
            u = cmds.input
            q_cmd_now = q_att
        else:
            if fsw.ideal:
                st = fsw.ideal_state
                st["tick"] = k
                st["r_I_m"] = y[R_I]
                st["v_I_m_s"] = y[V_I]
                st["q_BI"] = y[Q_BI]
                st["omega_B_rad_s"] = y[OMEGA_B]
            if k == ag_tick:
                gate("ag", loop.thrust.q_BI_cmd)
            if k == tg_tick:
                gate("tg", loop.thrust.q_BI_cmd)
            cmd = fsw.step(pkt)
            u = cmds.convert(cmd)
            q_cmd_now = cmd.q_BI_cmd
        if k % trk_div == 0:
            _record(
                rec.row(),
                ix,
                k,
                rate,
                truth,
                fsw,
                site,
                r_ref,
                v_ref,
                cmd,
                u,
                q_cmd_now,
                options.open_loop,
                open_plan,
            )
        # truth: one flight tick = p truth ticks
        for j in range(p):
            mass = float(y[MASS])
            if u.thrust_N > 0.0 and mass > 0.0:
                dv += u.thrust_N / mass * inv_rate
            effort += (
                abs(u.torque_B_Nm[0]) + abs(u.torque_B_Nm[1]) + abs(u.torque_B_Nm[2])
            ) * inv_rate
            frame = truth.step(u)
            if j < p - 1:  # samples of the truth ticks inside one flight tick
                bridge.absorb(frame)
        k += 1
        if progress is not None and k % rate == 0:
            progress(k)
        if not options.open_loop and k > tg_tick:
            # touchdown: the first truth tick at or below the site plane (z_L <= 0)
            t = truth.tick / truth.tick_rate_hz
            r_L, _v = site.state_L_from_I(y[R_I], y[V_I], t)
            if r_L[2] <= 0.0:
                gate("touchdown", loop.thrust.q_BI_cmd)
                touchdown = True
                break
    if options.open_loop and k >= tg_tick and "tg" not in gates:
        gate("tg", q_att)
    loop_s = time.perf_counter() - t_loop0
    if progress is not None:
        progress(k)
    modes = {m.name.lower(): int(loop.mode_tick[int(m)]) for m in FlightMode}
    planned = sum(
        s["propellant_kg"]
        for s in fsw.guidance_solves()
        if s["used"] and s["phase"] != "ap_nominal"
    )
    return FlightRecord(
        scenario=sc,
        options=options,
        columns=rec.columns(),
        gates=gates,
        guidance_solves=fsw.guidance_solves(),
        mode_ticks=modes,
        mode_flags=int(loop.mode_flags),
        initial_mass_kg=m0 + sc.actuators.mass_error_kg,
        delta_v_m_s=dv,
        control_effort_Nms=effort,
        planned_propellant_kg=planned,
        wall_time_s=time.perf_counter() - wall0,
        build_time_s=build_s,
        loop_time_s=loop_s,
        ticks=k,
        tick_rate_hz=rate,
        ag_tick=ag_tick,
        tg_tick=tg_tick,
        touchdown=touchdown,
        cycle_slips=int(loop.scheduler.cycle_slips),
        worst_step_time_s=float(loop.scheduler.worst_step_time_s),
        info={
            "final_mass_kg": float(y[MASS]),
            "final_tick": truth.tick,
            "open_loop_ticks_below_min_thrust": below_min,
        },
    )


def _open_loop_command(fsw, plan, k, y, roll_ref, q_prev, site) -> tuple[float, Array]:
    """Thrust [N] and attitude of the planned control in force at tick ``k`` (ZOH)."""
    n = plan.n_intervals
    i = (k - plan.t0_tick) // plan.node_ticks
    i = min(max(i, 0), n - 1)
    tau = plan.accel_m_s2[i]
    if plan.frame == PlanFrame.L:
        tau_I = site.R_LI(k / fsw.tick_rate_hz).T @ tau
    else:
        tau_I = np.array(tau)
    a = float(np.linalg.norm(tau_I))
    if a <= 0.0:
        return 0.0, q_prev.copy()
    # thrust held over the tick while the mass drops: T = |tau| m_mid makes the tick's mean
    # acceleration |tau| (with m_mid = m - 0.5 alpha T h: T = |tau| m / (1 + alpha |tau| h / 2));
    # T = |tau| m would bias every tick by +alpha T h / (2 m) (~1.4 m downrange at the AG)
    h = 1.0 / fsw.tick_rate_hz
    thrust = a * float(y[MASS]) / (1.0 + 0.5 * fsw.loop.engine.alpha_s_m * a * h)
    return thrust, _attitude_along(tau_I, roll_ref, q_prev)


def _record(row, ix, k, rate, truth, fsw, site, r_ref, v_ref, cmd, u, q_cmd, open_loop, plan):
    y = truth.y
    t = k / rate
    R_LI = site.R_LI(t)
    r_L, v_L = site.state_L_from_I(y[R_I], y[V_I], t)
    row[ix["t_s"]] = t
    loop = fsw.loop
    row[ix["mode"]] = float(loop.mode) if not open_loop else (1.0 if k < fsw.ag_tick else 2.0)
    row[ix["r_L_x_m"] : ix["r_L_x_m"] + 3] = r_L
    row[ix["v_L_x_m_s"] : ix["v_L_x_m_s"] + 3] = v_L
    pl = plan if open_loop else loop.plan
    if pl.valid:
        reference_state(pl, k, r_ref, v_ref)
        if pl.frame == PlanFrame.I:
            rr, vv = site.state_L_from_I(r_ref, v_ref, t)
        else:
            rr, vv = r_ref, v_ref
        row[ix["ref_r_L_x_m"] : ix["ref_r_L_x_m"] + 3] = rr
        row[ix["ref_v_L_x_m_s"] : ix["ref_v_L_x_m_s"] + 3] = vv
    if not open_loop and not fsw.ideal:
        ekf = loop.ekf
        row[ix["est_err_x_m"] : ix["est_err_x_m"] + 3] = R_LI @ (ekf.r_I_m - y[R_I])
        row[ix["est_err_vx_m_s"] : ix["est_err_vx_m_s"] + 3] = R_LI @ (ekf.v_I_m_s - y[V_I])
        # sigma per I axis mapped to L axes (diagonal approximation of R P R^T)
        P = ekf.P
        Pr = R_LI @ P[0:3, 0:3] @ R_LI.T
        Pv = R_LI @ P[3:6, 3:6] @ R_LI.T
        row[ix["sigma_x_m"] : ix["sigma_x_m"] + 3] = np.sqrt(np.diag(Pr))
        row[ix["sigma_vx_m_s"] : ix["sigma_vx_m_s"] + 3] = np.sqrt(np.diag(Pv))
        row[ix["att_est_err_deg"]] = angle_deg(ekf.q_BI, y[Q_BI])
    row[ix["thrust_cmd_N"]] = u.thrust_N
    row[ix["thrust_true_N"]] = float(y[THRUST])
    row[ix["throttle"]] = u.thrust_N / fsw.loop.engine.thrust_max_N
    R_BI = dcm_from_quat(y[Q_BI])
    row[ix["thrust_dir_L_x"] : ix["thrust_dir_L_x"] + 3] = R_LI @ R_BI[2]
    R_cmd = dcm_from_quat(q_cmd)
    row[ix["cmd_dir_L_x"] : ix["cmd_dir_L_x"] + 3] = R_LI @ R_cmd[2]
    row[ix["att_err_deg"]] = angle_deg(q_cmd, y[Q_BI])
    row[ix["torque_x_Nm"] : ix["torque_x_Nm"] + 3] = u.torque_B_Nm
    row[ix["omega_x_deg_s"] : ix["omega_x_deg_s"] + 3] = np.degrees(y[OMEGA_B])
    row[ix["mass_true_kg"]] = float(y[MASS])
    row[ix["mass_fsw_kg"]] = loop.mass_kg
