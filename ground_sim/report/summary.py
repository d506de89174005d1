"""``summary.json`` of a SIL flight: gate errors, touchdown errors against Table 2.3,
propellant, delta-V, attitude control effort and the guidance solves (issue 6 ``--json``).

Conventions (all L frame: x south, y east, z up; velocity relative to the surface):

- ``ag_*`` / ``tg_*``: true state at the AG tick (660 s) / TG tick (712 s) minus the gate
  of eq. 2.7 / eq. 2.8;
- ``touchdown_position_error_m``: true position at the first tick with ``z_L <= 0``
  (the site is the origin); ``touchdown_velocity_m_s``: true velocity there, and
  ``touchdown_velocity_error_m_s`` that minus the nominal vertical descent (0, 0, -1.5);
  Table 2.3's velocity limit applies to the error;
- ``touchdown_attitude_error_deg``: rotation vector (about B x, y, z) of the error
  quaternion ``q_e = q (x) q_cmd^-1`` (eq. 7.3) between the true and the commanded
  (upright) attitude; ``touchdown_tilt_deg``: angle of +z_B from the local vertical;
- ``touchdown_rate_deg_s``: true body rate relative to the (slowly rotating) L frame, in B.
"""

from __future__ import annotations

import math

import numpy as np

from flightsw.attitude.quaternion import dcm_from_quat, quat_error

#: Thesis results the report puts side by side (ch. 6, 7.2.2, 8.4).
THESIS = {
    "table_7_1_reference": {
        "tg_position_error_m": 0.12,
        "tg_velocity_error_mm_s": 3.0,
        "propellant_kg": 808.4,
    },
    "table_8_4": {
        "tg_mean_m": [0.001, -0.099, -0.012],
        "tg_3sigma_m": [0.187, 0.196, 0.182],
        "tg_velocity_3sigma_mm_s": [41, 41, 41],
        "propellant_kg": 808.45,
    },
    "table_6_1_ag_error_m": {"5": 11.55, "4": 9.19, "3": 6.85, "2": 4.54, "1": 2.01},
    "table_6_2_tg_error_cm": {"1": 5.42, "0.5": 2.83},
    "fig_6_3_uncorrected_equator": {"ag_position_error_m": 3000.0, "ag_velocity_error_m_s": 4.6},
    "ap_rotation_only": {"tg_position_error_m": 0.105, "tg_velocity_error_mm_s": 5.87},
}


def _vec(a) -> list[float]:
    return [float(x) for x in a]


def _rotvec_deg(q_e: np.ndarray) -> np.ndarray:
    v = np.asarray(q_e[:3], dtype=float)
    s = float(np.linalg.norm(v))
    if s == 0.0:
        return np.zeros(3)
    ang = 2.0 * math.atan2(s, float(q_e[3]))
    if ang > math.pi:
        ang -= 2.0 * math.pi
    return np.degrees(v / s * ang)


def summarize(rec) -> dict:
    """The summary dictionary of a :class:`~ground_sim.sil.FlightRecord`."""
    sc = rec.scenario
    req = sc.requirements
    ag = np.asarray(sc.approach_gate.r_L_m), np.asarray(sc.approach_gate.v_L_m_s)
    tg = np.asarray(sc.terminal_gate.r_L_m), np.asarray(sc.terminal_gate.v_L_m_s)
    out: dict = {
        "scenario": sc.scenario.name,
        "navigation": "open-loop" if rec.options.open_loop else rec.options.navigation,
        "solver": rec.options.solver,
        "seed": int(sc.sensors.seed),
        "gravity_degree": int(sc.truth.gravity_degree),
        "gravity_degree_ap": int(sc.truth.gravity_degree_ap or sc.truth.gravity_degree),
        "rotation": bool(sc.truth.rotation),
        "rotation_correction": bool(rec.options.rotation_correction),
        "third_bodies": list(sc.truth.third_bodies),
        "mbp_dt_s": rec.options.mbp_dt_s or sc.guidance.mbp.dt_s,
        "ap_dt_s": rec.options.ap_dt_s or sc.guidance.ap.dt_s,
    }
    g = rec.gates
    for name, (r_t, v_t) in (("ag", ag), ("tg", tg)):
        s = g.get(name)
        if s is None:
            out[f"{name}_position_error_m"] = None
            out[f"{name}_velocity_error_m_s"] = None
            continue
        dr, dvv = s.r_L_m - r_t, s.v_L_m_s - v_t
        out[f"{name}_position_error_m"] = _vec(dr)
        out[f"{name}_velocity_error_m_s"] = _vec(dvv)
        out[f"{name}_position_error_norm_m"] = float(np.linalg.norm(dr))
        out[f"{name}_velocity_error_norm_m_s"] = float(np.linalg.norm(dvv))
    td = g.get("touchdown")
    m_end = td.mass_kg if td is not None else rec.info["final_mass_kg"]
    out["propellant_kg"] = float(rec.initial_mass_kg - m_end)
    if "tg" in g:
        out["propellant_to_tg_kg"] = float(rec.initial_mass_kg - g["tg"].mass_kg)
    out["planned_propellant_kg"] = float(rec.planned_propellant_kg)
    out["delta_v_m_s"] = float(rec.delta_v_m_s)
    out["attitude_control_effort_Nms"] = float(rec.control_effort_Nms)
    checks = {}
    if td is not None:
        v_nom = np.array([0.0, 0.0, -sc.descent.speed_m_s])
        q_e = quat_error(td.q_BI_cmd, td.q_BI)
        att = _rotvec_deg(q_e if q_e[3] >= 0 else -q_e)
        # body rate relative to L: omega_B - R_BI omega_moon (z_I)
        w_moon = np.array([0.0, 0.0, sc.moon.rotation_rate_rad_s if sc.truth.rotation else 0.0])
        R_BI = dcm_from_quat(td.q_BI)
        w_rel = np.degrees(td.omega_B_rad_s - R_BI @ w_moon)
        from flightsw.mission.geometry import site_frame

        R_LI = site_frame(sc, rotation=sc.truth.rotation).R_LI(td.t_s)
        up_B_L = R_LI @ R_BI[2]
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(up_B_L[2])))))
        out["touchdown_time_s"] = float(td.t_s)
        out["touchdown_position_error_m"] = _vec(td.r_L_m)
        out["touchdown_velocity_m_s"] = _vec(td.v_L_m_s)
        out["touchdown_velocity_error_m_s"] = _vec(td.v_L_m_s - v_nom)
        out["touchdown_attitude_error_deg"] = _vec(att)
        out["touchdown_tilt_deg"] = tilt
        out["touchdown_rate_deg_s"] = _vec(w_rel)
        checks = {
            "position": bool(np.all(np.abs(td.r_L_m) <= np.asarray(req.position_m))),
            "velocity": bool(np.all(np.abs(td.v_L_m_s - v_nom) <= np.asarray(req.velocity_m_s))),
            "attitude": bool(np.all(np.abs(att) <= np.asarray(req.attitude_deg))),
            "rate": bool(np.all(np.abs(w_rel) <= np.asarray(req.rate_deg_s))),
        }
    else:
        for k in (
            "touchdown_position_error_m",
            "touchdown_velocity_m_s",
            "touchdown_attitude_error_deg",
            "touchdown_rate_deg_s",
        ):
            out[k] = None
    out["requirements"] = {
        "position_m": list(req.position_m),
        "velocity_m_s": list(req.velocity_m_s),
        "attitude_deg": list(req.attitude_deg),
        "rate_deg_s": list(req.rate_deg_s),
    }
    out["requirement_checks"] = checks
    out["requirements_met"] = bool(td is not None and checks and all(checks.values()))
    out["touchdown"] = bool(rec.touchdown)
    if rec.options.open_loop:
        out["open_loop_thrust_clamped"] = bool(rec.options.clamp_open_loop_thrust)
        out["open_loop_ticks_below_min_thrust"] = int(
            rec.info.get("open_loop_ticks_below_min_thrust", 0)
        )
    out["guidance_solves"] = rec.guidance_solves
    out["mode_ticks"] = rec.mode_ticks
    out["mode_flags"] = rec.mode_flags
    out["cycle_slips"] = rec.cycle_slips
    out["worst_step_time_s"] = rec.worst_step_time_s
    out["flight_ticks"] = rec.ticks
    out["build_time_s"] = rec.build_time_s
    out["loop_time_s"] = rec.loop_time_s
    out["wall_time_s"] = rec.wall_time_s
    return out


def deterministic_part(summary: dict) -> dict:
    """The summary without wall-clock fields (two seeded flights must agree bit for bit)."""
    drop = {"wall_time_s", "build_time_s", "loop_time_s", "worst_step_time_s", "cycle_slips"}
    out = {k: v for k, v in summary.items() if k not in drop}
    out["guidance_solves"] = [
        {k: v for k, v in s.items() if k not in ("solve_time_s", "wall_time_s")}
        for s in summary.get("guidance_solves", [])
    ]
    return out
