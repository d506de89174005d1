"""The 10 Hz time series of a SIL flight: column names, units and meaning, CSV output.

Frames: L is the landing-site frame (x south, y east, z up; velocity relative to the
rotating surface); B the body frame. "ref" is the guidance plan in force (cubic Hermite
between nodes, 7.2.1) mapped into L; "est_err" the EKF estimate minus the truth, in L
axes; "sigma" the EKF 1-sigma (sqrt of the diagonal of R_LI P R_LI^T). Empty cells are
quantities that do not apply (no EKF with ideal navigation, no plan yet).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from ground_sim.report.atomic import write_atomic, write_json_atomic

#: name -> (unit, description)
COLUMNS: dict[str, tuple[str, str]] = {
    "t_s": ("s", "time since PDI (tick / flight tick rate)"),
    "mode": ("-", "flight mode: 0 IDLE, 1 MBP, 2 AP, 3 DESCENT, 4 TOUCHDOWN, 5 SAFE"),
    "r_L_x_m": ("m", "true position in L, x (south)"),
    "r_L_y_m": ("m", "true position in L, y (east)"),
    "r_L_z_m": ("m", "true position in L, z (up: height above the site plane)"),
    "v_L_x_m_s": ("m/s", "true velocity relative to the surface, L x"),
    "v_L_y_m_s": ("m/s", "true velocity relative to the surface, L y"),
    "v_L_z_m_s": ("m/s", "true velocity relative to the surface, L z"),
    "ref_r_L_x_m": ("m", "planned position (plan in force) in L, x"),
    "ref_r_L_y_m": ("m", "planned position in L, y"),
    "ref_r_L_z_m": ("m", "planned position in L, z"),
    "ref_v_L_x_m_s": ("m/s", "planned velocity in L, x"),
    "ref_v_L_y_m_s": ("m/s", "planned velocity in L, y"),
    "ref_v_L_z_m_s": ("m/s", "planned velocity in L, z"),
    "est_err_x_m": ("m", "EKF position estimate minus truth, L x"),
    "est_err_y_m": ("m", "EKF position error, L y"),
    "est_err_z_m": ("m", "EKF position error, L z"),
    "est_err_vx_m_s": ("m/s", "EKF velocity estimate minus truth, L x"),
    "est_err_vy_m_s": ("m/s", "EKF velocity error, L y"),
    "est_err_vz_m_s": ("m/s", "EKF velocity error, L z"),
    "sigma_x_m": ("m", "EKF position 1-sigma, L x"),
    "sigma_y_m": ("m", "EKF position 1-sigma, L y"),
    "sigma_z_m": ("m", "EKF position 1-sigma, L z"),
    "sigma_vx_m_s": ("m/s", "EKF velocity 1-sigma, L x"),
    "sigma_vy_m_s": ("m/s", "EKF velocity 1-sigma, L y"),
    "sigma_vz_m_s": ("m/s", "EKF velocity 1-sigma, L z"),
    "att_est_err_deg": ("deg", "angle between EKF and true attitude"),
    "thrust_cmd_N": ("N", "commanded main-engine thrust (0 when the engine is off)"),
    "thrust_true_N": ("N", "actual thrust of the truth engine model"),
    "throttle": ("-", "commanded thrust / the engine maximum (vehicle.engine.thrust_max_N)"),
    "thrust_dir_L_x": ("-", "true thrust axis +z_B in L, x"),
    "thrust_dir_L_y": ("-", "true thrust axis in L, y"),
    "thrust_dir_L_z": ("-", "true thrust axis in L, z"),
    "cmd_dir_L_x": ("-", "commanded thrust axis in L, x"),
    "cmd_dir_L_y": ("-", "commanded thrust axis in L, y"),
    "cmd_dir_L_z": ("-", "commanded thrust axis in L, z"),
    "att_err_deg": ("deg", "angle between commanded and true attitude"),
    "torque_x_Nm": ("N m", "commanded RCS torque, B x"),
    "torque_y_Nm": ("N m", "commanded RCS torque, B y"),
    "torque_z_Nm": ("N m", "commanded RCS torque, B z"),
    "omega_x_deg_s": ("deg/s", "true body rate, B x"),
    "omega_y_deg_s": ("deg/s", "true body rate, B y"),
    "omega_z_deg_s": ("deg/s", "true body rate, B z"),
    "mass_true_kg": ("kg", "true total mass"),
    "mass_fsw_kg": ("kg", "on-board mass book-keeping (eq. 4.4)"),
}


def write_csv(path: str | Path, columns: dict[str, np.ndarray]) -> Path:
    """CSV with one header row (names of :data:`COLUMNS`), ``repr`` floats (round trip),
    empty cells for NaN."""
    names = list(COLUMNS)
    data = [columns[n] for n in names]
    n = len(data[0]) if data else 0

    def fmt(v: float) -> str:
        return "" if not math.isfinite(v) else repr(float(v))

    def writer(f) -> None:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(names)
        for i in range(n):
            w.writerow([fmt(c[i]) for c in data])

    return write_atomic(path, writer)


def write_columns_doc(path: str | Path) -> Path:
    """``timeseries_columns.json``: name -> {unit, description}."""
    return write_json_atomic(
        path, {k: {"unit": u, "description": d} for k, (u, d) in COLUMNS.items()}
    )


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read a time series written by :func:`write_csv` (NaN for empty cells)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names = rows[0]
    arr = np.array([[float(x) if x else math.nan for x in r] for r in rows[1:]], dtype=float)
    arr = arr.reshape(len(rows) - 1, len(names))
    return {n: arr[:, i] for i, n in enumerate(names)}
