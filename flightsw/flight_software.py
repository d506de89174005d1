"""The flight software: :class:`GncLoop` plus the convex guidance, behind one flight
interface (issue 6; thesis Fig. A.2, ch. 4, 7, 8).

``FlightSoftware(config)`` is everything the lander runs::

    fsw = FlightSoftware(FlightSoftwareConfig(scenario, navigation="ekf", solver="ecos"))
    fsw.reset(InitialEstimate(r_I_m, v_I_m_s, q_BI, mass_kg))   # plans the MBP (PDI)
    cmd = fsw.step(packet)           # SensorPacket -> ActuatorCommand, every tick
    fsw.guidance_log                 # telemetry: one row per guidance solve
    fsw.loop.telemetry               # 10 Hz ring of the GNC loop

Guidance (thesis 4.4):

- at :meth:`reset` (PDI) the main braking phase is solved in the inertial frame I from
  the initial estimate (LTV, eq. 4.77; the target is the approach gate where it will be at
  t_f with its surface velocity added, ch. 6 "Lunar Rotation") into ``loop.plan``; the
  nominal approach phase from the MBP's planned AG state is solved into ``loop.plan_ap``
  as the fall-back plan;
- at the approach gate the GNC loop's mode logic calls :meth:`_replan_ap`, which solves the
  AP in the landing-site frame L (time-variant g, eq. 4.84; glide slope eq. 4.66; sensor
  pointing eq. 4.73) from the *current estimate* and the on-board mass, into its own plan
  buffer, and copies it into ``loop.plan_ap`` only when the solve is usable (status OK or
  OK_INACCURATE and the independent check passed).

Every solve writes one row of :data:`GUIDANCE_LOG_DTYPE` (phase, tick, status, passes,
solver iterations, solver time, wall time, cost, planned propellant) into the preallocated
:attr:`FlightSoftware.guidance_log`.

Navigation is ``"ekf"`` (thesis 8.3) or ``"ideal"`` (thesis 7.2.2 / 7.3: "ideal
navigation", the true state feeds the controllers). In ideal mode the ground writes the
true state into the fixed-layout record :attr:`FlightSoftware.ideal_state`
(:data:`IDEAL_STATE_DTYPE`, a test port like a HIL truth-injection bus) before each
:meth:`step`; the EKF is replaced by :class:`IdealNavigation`.

Memory: the guidance problems, their conic layouts and solvers, both plan buffers and
the log are built in ``__init__``; :meth:`step` between guidance events allocates nothing
(tests/test_sil_fixed_memory.py). The solves themselves (at PDI and AG) are mode events
whose allocations are the backends' (ECOS/Clarabel Python wrappers).

This module imports only ``flightsw`` and numpy (design.md: never ground_sim, codegen,
cvxpy). Generated solvers are loaded by module name (:func:`make_solver_backend`).
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from flightsw.control.gnc_loop import GncLoop
from flightsw.control.guidance_plan import GuidancePlan, PlanFrame
from flightsw.errors import ConfigError
from flightsw.guidance.backends import backend_names, make_backend
from flightsw.guidance.iteration import IterationResult
from flightsw.guidance.phases import PhaseProblem, ap_problem, gravity_L, mbp_problem
from flightsw.guidance.phases import sensor_pointing_axes as _pointing
from flightsw.guidance.solver import GuidanceSolver, Trajectory
from flightsw.guidance.status import SolveStatus
from flightsw.interface import ActuatorCommand, SensorPacket
from flightsw.mission.geometry import gate_state_I, site_frame
from flightsw.mission.scenario import Scenario
from flightsw.navigation.ekf import N_STATE, NavFlags, NavPhase

Array = NDArray[np.float64]

#: Names accepted for ``solver`` (the generated ones only once codegen has built them).
PYTHON_SOLVERS = ("ecos", "clarabel")
GENERATED_SOLVERS = ("generated-ecos", "generated-qoco")
NAVIGATION_MODES = ("ekf", "ideal")

#: module that registers the generated backends (written by the codegen issue; loaded by
#: name so that flightsw never imports codegen)
_GENERATED_MODULE = "flightsw.guidance.generated_backend"


class GuidancePhase:
    """Codes of :data:`GUIDANCE_LOG_DTYPE` ``phase``."""

    MBP = 0  #: main braking phase, solved at PDI (frame I)
    AP_NOMINAL = 1  #: approach phase from the planned AG state (fall-back plan, frame L)
    AP = 2  #: approach phase re-planned at the AG from the current estimate (frame L)
    NAMES = ("mbp", "ap_nominal", "ap")


#: One guidance solve. ``tick``: when it was made [tick]; ``status``: SolveStatus code;
#: ``passes``: successive solves (4.2.2/4.2.3); ``iterations``: solver iterations summed;
#: ``solve_time_s``: solver-reported time summed over the passes [s]; ``wall_time_s``: the
#: whole phase solve incl. data refill and checks [s]; ``cost_m_s``: delta-V of the plan
#: [m/s]; ``propellant_kg``: planned propellant [kg]; ``used``: the plan was flown;
#: ``converged``: the successive passes met the cost tolerance (4.2.3) before the cap.
GUIDANCE_LOG_DTYPE = np.dtype(
    [
        ("phase", "<u4"),
        ("status", "<u4"),
        ("tick", "<i8"),
        ("passes", "<i8"),
        ("iterations", "<i8"),
        ("solve_time_s", "<f8"),
        ("wall_time_s", "<f8"),
        ("cost_m_s", "<f8"),
        ("propellant_kg", "<f8"),
        ("used", "<u4"),
        ("converged", "<u4"),
    ],
    align=True,
)

#: The ideal-navigation test port: the true state at ``tick`` (I frame; Shuster q_BI;
#: body rate in B [rad/s]).
IDEAL_STATE_DTYPE = np.dtype(
    [
        ("tick", "<i8"),
        ("r_I_m", "<f8", (3,)),
        ("v_I_m_s", "<f8", (3,)),
        ("q_BI", "<f8", (4,)),
        ("omega_B_rad_s", "<f8", (3,)),
    ],
    align=True,
)


@dataclass(frozen=True)
class FlightSoftwareConfig:
    """Build-time configuration of :class:`FlightSoftware`.

    ``scenario``: the mission (its ``[flightsw]`` table tunes the GNC loop);
    ``navigation``: ``"ekf"`` or ``"ideal"``; ``solver``: guidance backend
    (:data:`PYTHON_SOLVERS`, :data:`GENERATED_SOLVERS`); ``formulation``: ``"sparse"`` or
    ``"condensed"``; ``rotation``: the on-board site frame rotates with the Moon (ch. 6);
    ``rotation_correction``: the MBP aims at the AG where it will be at t_f, with its
    surface velocity (ch. 6; ``False`` reproduces the uncorrected case of Fig. 6.3);
    ``mbp_dt_s`` / ``ap_dt_s``: guidance node spacing [s] (default: the scenario's, 5 s /
    1 s); ``replan_ap``: re-plan the AP at the AG from the current estimate (else fly the
    nominal AP plan).
    """

    scenario: Scenario
    navigation: str = "ekf"
    solver: str = "ecos"
    formulation: str = "sparse"
    rotation: bool = True
    rotation_correction: bool = True
    mbp_dt_s: float | None = None
    ap_dt_s: float | None = None
    replan_ap: bool = True

    def __post_init__(self) -> None:
        if self.navigation not in NAVIGATION_MODES:
            raise ConfigError(
                f"{self.navigation!r}; allowed: {', '.join(NAVIGATION_MODES)}", key="navigation"
            )


@dataclass(frozen=True)
class InitialEstimate:
    """On-board knowledge at PDI: position [m] and velocity [m/s] in I, attitude q_BI
    (Shuster) and mass [kg]."""

    r_I_m: Array
    v_I_m_s: Array
    q_BI: Array
    mass_kg: float


def make_solver_backend(name: str):
    """Guidance backend by name. ``generated-*`` names are registered by the module the
    codegen issue ships (loaded by name); a clear :class:`ConfigError` says what is missing."""
    if name in GENERATED_SOLVERS and name not in backend_names():
        try:
            mod = importlib.import_module(_GENERATED_MODULE)
            mod.register()
        except ImportError as exc:
            raise ConfigError(
                f"{name!r} needs the generated C solver adapter ({_GENERATED_MODULE}), which "
                f"is not installed ({exc}); build it with `pinpoint codegen build` "
                f"(codegen extra) or use one of: {', '.join(PYTHON_SOLVERS)}",
                key="solver",
            ) from None
    if name not in backend_names():
        allowed = ", ".join(dict.fromkeys((*backend_names(), *GENERATED_SOLVERS)))
        raise ConfigError(f"unknown solver {name!r}; allowed: {allowed}", key="solver")
    try:
        return make_backend(name)
    except (ImportError, OSError, FileNotFoundError) as exc:
        raise ConfigError(
            f"{name!r} is registered but its compiled artefact cannot be loaded ({exc}); "
            "build it with `pinpoint codegen build`",
            key="solver",
        ) from None


class IdealNavigation:
    """Navigation replaced by the true state (thesis 7.2.2: "ideal navigation").

    Offers what :class:`~flightsw.control.GncLoop` reads from its
    :class:`~flightsw.navigation.Ekf` (``r_I_m``, ``v_I_m_s``, ``q_BI``,
    ``omega_B_rad_s``, ``p_diag``, ``flags``, ``phase``) over preallocated buffers;
    :meth:`load` copies the ideal-state record in place. Propagation and update are no-ops.
    """

    def __init__(self) -> None:
        self.x = np.zeros(N_STATE)
        self.r_I_m = self.x[0:3]
        self.v_I_m_s = self.x[3:6]
        self.q_BI = self.x[6:10]
        self.q_BI[3] = 1.0
        self._w = np.zeros(3)
        self.p_diag = np.zeros(N_STATE)  # exact knowledge: zero covariance
        self.flags = NavFlags.NONE
        self.phase = NavPhase.MBP
        self.counts = np.zeros(16, dtype=np.int64)

    @property
    def omega_B_rad_s(self) -> Array:
        """True body rate in B [rad/s]."""
        return self._w

    def load(self, rec: np.ndarray) -> None:
        """Copy the true state of an :data:`IDEAL_STATE_DTYPE` record (no allocation)."""
        self.r_I_m[:] = rec["r_I_m"]
        self.v_I_m_s[:] = rec["v_I_m_s"]
        self.q_BI[:] = rec["q_BI"]
        self._w[:] = rec["omega_B_rad_s"]

    def reset(self, r_I_m: Array, v_I_m_s: Array, q_BI: Array, p0_diag=None) -> None:
        self.r_I_m[:] = r_I_m
        self.v_I_m_s[:] = v_I_m_s
        self.q_BI[:] = q_BI
        self.flags = NavFlags.NONE
        self.set_phase(NavPhase.MBP)

    def set_phase(self, phase: NavPhase) -> None:
        self.phase = NavPhase(phase)

    def clear_flags(self) -> None:
        self.flags = NavFlags.NONE

    def propagate_packet(self, pkt: object, n_steps: int = 1) -> None:
        """The true state is copied every step, so elapsed periods need no sub-steps."""
        self.flags |= NavFlags.PROPAGATED

    def update_packet(self, pkt: object) -> None:
        return None


class FlightSoftware:
    """The on-board software of one lander (module docstring)."""

    def __init__(self, config: FlightSoftwareConfig | Scenario) -> None:
        if isinstance(config, Scenario):
            config = FlightSoftwareConfig(config)
        self.config = config
        sc = config.scenario
        self.scenario = sc
        self.loop = GncLoop(sc, rotation=config.rotation)
        self.tick_rate_hz = int(self.loop.tick_rate_hz)
        self.ideal = config.navigation == "ideal"
        self.ideal_state = np.zeros((), dtype=IDEAL_STATE_DTYPE)
        self.ideal_state["q_BI"][3] = 1.0
        if self.ideal:
            self.loop.ekf = IdealNavigation()  # type: ignore[assignment]
        # guidance problems and solvers: layouts and buffers built once
        self.mbp: PhaseProblem = mbp_problem(sc, dt_s=config.mbp_dt_s)
        self.ap: PhaseProblem = ap_problem(sc, sc.vehicle.wet_mass_kg, dt_s=config.ap_dt_s)
        self.mbp_solver = GuidanceSolver(
            self.mbp.structure,
            formulation=config.formulation,
            solver=config.solver,
            backend=make_solver_backend(config.solver),
        )
        self.ap_solver = GuidanceSolver(
            self.ap.structure,
            formulation=config.formulation,
            solver=config.solver,
            backend=make_solver_backend(config.solver),
        )
        for name, prob in (("mbp", self.mbp), ("ap", self.ap)):
            if prob.structure.n_steps + 1 > self.loop.plan.capacity:
                raise ConfigError(
                    f"{prob.structure.n_steps} {name} intervals exceed the plan capacity; "
                    f"allowed at most {self.loop.plan.capacity - 1} "
                    "(flightsw.guidance_plan_capacity)",
                    key=f"guidance.{name}.dt_s",
                )
        self._node_ticks_mbp = self._node_ticks(self.mbp.data.dt_s, "guidance.mbp.dt_s")
        self._node_ticks_ap = self._node_ticks(self.ap.data.dt_s, "guidance.ap.dt_s")
        self.ag_tick = self._node_ticks_mbp * self.mbp.structure.n_steps
        self.tg_tick = self.ag_tick + self._node_ticks_ap * self.ap.structure.n_steps
        # fixed AP targets and the MBP target of ch. 6 (with or without the correction)
        self._site = site_frame(sc, rotation=config.rotation)
        rf, vf = gate_state_I(
            sc,
            sc.approach_gate,
            sc.approach_gate.time_of_flight_s,
            rotation=config.rotation and config.rotation_correction,
        )
        self.mbp.data.rf_m[:] = rf
        self.mbp.data.vf_m_s[:] = vf
        self._gamma_rad = math.radians(sc.guidance.ap.sensor_offset_deg)
        self._ap_buffer = GuidancePlan(self.loop.plan.capacity, self.tick_rate_hz)
        self._ap_nominal = GuidancePlan(self.loop.plan.capacity, self.tick_rate_hz)
        self.guidance_log = np.zeros(8, dtype=GUIDANCE_LOG_DTYPE)
        self.guidance_count = 0
        self.results: dict[int, IterationResult] = {}  # ground read-out of the last solves
        self.initial_attitude_cmd = np.array([0.0, 0.0, 0.0, 1.0])
        self._planned_for: tuple | None = None
        self._plan_rows = 0
        if config.replan_ap:
            self.loop.replanner = self._replan_ap

    def _node_ticks(self, dt_s: float, key: str) -> int:
        n = dt_s * self.tick_rate_hz
        if abs(n - round(n)) > 1e-9 or round(n) < 1:
            raise ConfigError(
                f"dt = {dt_s:g} s is not a whole number of {self.tick_rate_hz} Hz ticks", key=key
            )
        return round(n)

    # -- guidance ---------------------------------------------------------------------------
    def _log(self, phase: int, tick: int, res: IterationResult, wall_s: float) -> int:
        i = self.guidance_count % self.guidance_log.size
        row = self.guidance_log[i]
        traj = res.trajectory
        row["phase"] = phase
        row["status"] = int(res.status)
        row["tick"] = tick
        row["passes"] = len(res.passes)
        row["iterations"] = res.solver_iterations
        row["solve_time_s"] = res.solve_time_s
        row["wall_time_s"] = wall_s
        row["cost_m_s"] = res.final.cost_m_s
        row["propellant_kg"] = traj.fuel_kg if traj is not None else math.nan
        row["used"] = 0
        row["converged"] = 1 if res.converged else 0
        self.guidance_count += 1
        self.results[phase] = res
        return i

    def _fill(
        self,
        plan: GuidancePlan,
        traj: Trajectory,
        t0_tick: int,
        node_ticks: int,
        frame: PlanFrame,
        status: int,
    ) -> bool:
        n = traj.tau_m_s2.shape[0]
        plan.begin(n, t0_tick, node_ticks, frame)
        plan.r_m[: n + 1] = traj.r_m
        plan.v_m_s[: n + 1] = traj.v_m_s
        plan.accel_m_s2[:n] = traj.tau_m_s2
        plan.z_ln_kg[: n + 1] = np.log(traj.mass_kg)
        return plan.commit(status)

    def plan_mbp(self, r_I_m: Array, v_I_m_s: Array, mass_kg: float, tick: int = 0) -> SolveStatus:
        """Solve the MBP (PDI -> AG, frame I) from an estimate into ``loop.plan``, then the
        nominal AP (from the planned AG state and mass) into ``loop.plan_ap``."""
        d = self.mbp.data
        d.r0_m[:] = r_I_m
        d.v0_m_s[:] = v_I_m_s
        d.m0_kg = float(mass_kg)
        d.r_nominal_m[:] = r_I_m  # pass 1 nominal: the initial position at every node (4.2.3)
        if self.mbp.structure.pointing:
            d.pointing_axes[:] = np.asarray(r_I_m) / np.linalg.norm(r_I_m)
        t0 = time.perf_counter()
        res = self.mbp.solve_with(self.mbp_solver)
        i = self._log(GuidancePhase.MBP, tick, res, time.perf_counter() - t0)
        self.loop.plan.valid = False
        self.loop.plan_ap.valid = False
        self._ap_nominal.valid = False
        if not res.status.usable or res.trajectory is None:
            return res.status
        traj = res.trajectory
        if self._fill(
            self.loop.plan, traj, tick, self._node_ticks_mbp, PlanFrame.I, int(res.status)
        ):
            self.guidance_log[i]["used"] = 1
        # nominal AP from the planned AG state (fall-back if the re-plan fails)
        t_ag = tick / self.tick_rate_hz + d.tf_s
        r_L, v_L = self._site.state_L_from_I(traj.r_m[-1], traj.v_m_s[-1], t_ag)
        ap_tick = tick + self.ag_tick
        st = self._solve_ap(r_L, v_L, float(traj.mass_kg[-1]), ap_tick, GuidancePhase.AP_NOMINAL)
        if st.usable:
            self.loop.plan_ap.copy_from(self._ap_buffer)
            self._ap_nominal.copy_from(self._ap_buffer)
        return res.status

    def _solve_ap(
        self, r0_L_m: Array, v0_L_m_s: Array, mass_kg: float, tick: int, phase: int
    ) -> SolveStatus:
        """AP (frame L) from ``(r0_L, v0_L, m0)`` into the private buffer ``_ap_buffer``."""
        d = self.ap.data
        d.r0_m[:] = r0_L_m
        d.v0_m_s[:] = v0_L_m_s
        d.m0_kg = float(mass_kg)
        r0 = d.r0_m[None, :]
        d.g_m_s2[:] = gravity_L(self.ap.frame, d.mu_m3_s2, r0)[0]  # pass 1: g(r0) (eq. 4.84)
        if self.ap.structure.pointing:
            d.pointing_axes[:] = _pointing(r0, self._gamma_rad)[0]
        t0 = time.perf_counter()
        res = self.ap.solve_with(self.ap_solver)
        i = self._log(phase, tick, res, time.perf_counter() - t0)
        if not res.status.usable or res.trajectory is None:
            return res.status
        ok = self._fill(
            self._ap_buffer, res.trajectory, tick, self._node_ticks_ap, PlanFrame.L, int(res.status)
        )
        if not ok:
            return SolveStatus.NUMERIC
        self.guidance_log[i]["used"] = 1 if phase == GuidancePhase.AP else 0
        return res.status

    def plan_ap_from(
        self, r_I_m: Array, v_I_m_s: Array, mass_kg: float, tick: int
    ) -> GuidancePlan | None:
        """Solve the AP from an inertial state at ``tick`` (mapped into L, velocity relative
        to the surface) and a mass; returns the private plan buffer on success, else None."""
        t_s = tick / self.tick_rate_hz
        r_L, v_L = self._site.state_L_from_I(r_I_m, v_I_m_s, t_s)
        status = self._solve_ap(r_L, v_L, mass_kg, tick, GuidancePhase.AP)
        return self._ap_buffer if status.usable else None

    def _replan_ap(self, loop: GncLoop, tick: int) -> int:
        """The GNC loop's AG hook: AP from the current estimate (L frame, velocity relative
        to the surface) and the on-board mass; copied into ``loop.plan_ap`` on success only."""
        t_s = tick / self.tick_rate_hz
        r_L, v_L = self._site.state_L_from_I(loop.ekf.r_I_m, loop.ekf.v_I_m_s, t_s)
        status = self._solve_ap(r_L, v_L, loop.mass_kg, tick, GuidancePhase.AP)
        if status.usable:
            loop.plan_ap.copy_from(self._ap_buffer)
            for k in range(min(self.guidance_count, self.guidance_log.size)):
                if self.guidance_log[k]["phase"] == GuidancePhase.AP_NOMINAL:
                    self.guidance_log[k]["used"] = 0
        else:
            for k in range(min(self.guidance_count, self.guidance_log.size)):
                if self.guidance_log[k]["phase"] == GuidancePhase.AP_NOMINAL:
                    self.guidance_log[k]["used"] = 1
        return int(status)

    # -- flight interface -------------------------------------------------------------------
    def reset(self, estimate: InitialEstimate, *, tick: int = 0) -> SolveStatus:
        """PDI: plan the MBP (and the nominal AP) from ``estimate`` unless already planned
        for the same position, velocity and mass, then reset the GNC loop. Returns the MBP
        status (the loop stays IDLE, engine off, when it is not usable)."""
        key = (
            tuple(np.asarray(estimate.r_I_m, float)),
            tuple(np.asarray(estimate.v_I_m_s, float)),
            float(estimate.mass_kg),
            tick,
        )
        if key != self._planned_for:
            self.guidance_count = 0
            self.guidance_log[:] = np.zeros((), dtype=GUIDANCE_LOG_DTYPE)
            self.plan_mbp(estimate.r_I_m, estimate.v_I_m_s, estimate.mass_kg, tick)
            self._planned_for = key
            if self.loop.plan.valid:
                # commanded attitude for the first guidance control (truth may start there)
                lp = self.loop
                lp.reset(
                    estimate.r_I_m,
                    estimate.v_I_m_s,
                    np.array([0, 0, 0, 1.0]),
                    estimate.mass_kg,
                    tick=tick,
                )
                lp.thrust.step(lp.plan.accel_m_s2[0], estimate.mass_kg)
                self.initial_attitude_cmd[:] = lp.thrust.q_BI_cmd
            self._plan_rows = self.guidance_count
        else:  # same PDI estimate: a previous flight may have replaced the plans
            self._restore_plans(tick)
            self.guidance_count = self._plan_rows  # forget that flight's AG re-plan rows
            for k in range(self._plan_rows):
                if self.guidance_log[k]["phase"] == GuidancePhase.AP_NOMINAL:
                    self.guidance_log[k]["used"] = 0
        self.loop.reset(
            estimate.r_I_m, estimate.v_I_m_s, estimate.q_BI, estimate.mass_kg, tick=tick
        )
        if self.ideal:
            rec = self.ideal_state
            rec["tick"] = tick
            rec["r_I_m"] = estimate.r_I_m
            rec["v_I_m_s"] = estimate.v_I_m_s
            rec["q_BI"] = estimate.q_BI
            rec["omega_B_rad_s"] = 0.0
        res = self.results.get(GuidancePhase.MBP)
        return res.status if res is not None else SolveStatus.INPUT_REJECTED

    def _restore_plans(self, tick: int) -> None:
        res = self.results.get(GuidancePhase.MBP)
        if res is not None and res.status.usable and res.trajectory is not None:
            self._fill(
                self.loop.plan,
                res.trajectory,
                tick,
                self._node_ticks_mbp,
                PlanFrame.I,
                int(res.status),
            )
        if self._ap_nominal.valid:
            self.loop.plan_ap.copy_from(self._ap_nominal)
        else:
            self.loop.plan_ap.valid = False

    def step(self, packet: SensorPacket) -> ActuatorCommand:
        """One tick: (ideal mode: load the true state) then the GNC loop's rate groups."""
        if self.ideal:
            self.loop.ekf.load(self.ideal_state)  # type: ignore[attr-defined]
        return self.loop.step(packet)

    # -- telemetry read-out (ground use: these allocate) ------------------------------------
    @property
    def mode(self) -> int:
        return int(self.loop.mode)

    def guidance_solves(self) -> list[dict]:
        """The guidance log as JSON-ready rows (``phase`` name, ``status`` label, ...)."""
        out = []
        for k in range(min(self.guidance_count, self.guidance_log.size)):
            row = self.guidance_log[k]
            out.append(
                {
                    "phase": GuidancePhase.NAMES[int(row["phase"])],
                    "status": SolveStatus(int(row["status"])).label,
                    "tick": int(row["tick"]),
                    "passes": int(row["passes"]),
                    "iterations": int(row["iterations"]),
                    "solve_time_s": float(row["solve_time_s"]),
                    "wall_time_s": float(row["wall_time_s"]),
                    "cost_m_s": _finite_or_none(row["cost_m_s"]),
                    "propellant_kg": _finite_or_none(row["propellant_kg"]),
                    "used": bool(row["used"]),
                    "converged": bool(row["converged"]),
                }
            )
        return out


def _finite_or_none(x: float) -> float | None:
    v = float(x)
    return v if math.isfinite(v) else None


def with_guidance_dt(sc: Scenario, mbp_dt_s: float | None, ap_dt_s: float | None) -> Scenario:
    """A scenario whose guidance node spacings are replaced (validated like the file)."""
    g = sc.guidance
    mbp = g.mbp if mbp_dt_s is None else dataclasses.replace(g.mbp, dt_s=mbp_dt_s)
    ap = g.ap if ap_dt_s is None else dataclasses.replace(g.ap, dt_s=ap_dt_s)
    return dataclasses.replace(sc, guidance=dataclasses.replace(g, mbp=mbp, ap=ap))


__all__ = [
    "GENERATED_SOLVERS",
    "GUIDANCE_LOG_DTYPE",
    "IDEAL_STATE_DTYPE",
    "NAVIGATION_MODES",
    "PYTHON_SOLVERS",
    "FlightSoftware",
    "FlightSoftwareConfig",
    "GuidancePhase",
    "IdealNavigation",
    "InitialEstimate",
    "make_solver_backend",
    "with_guidance_dt",
]
