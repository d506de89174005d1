"""Plots of a SIL flight (matplotlib, Agg backend, PNG written atomically).

``trajectory_3d.png`` (L frame), ``altitude_downrange.png``, ``thrust.png`` (magnitude and
direction), ``attitude.png`` (commanded vs actual thrust-axis elevation/azimuth, error),
``tracking_errors.png`` (truth minus plan, L axes), ``ekf_errors.png`` (EKF error with
+-3 sigma, MBP and AP panels as Fig. 8.2), ``throttle_mass.png``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ground_sim.report.atomic import save_figure_atomic


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _phase_lines(ax, c, ag_t, tg_t) -> None:
    for t, lab in ((ag_t, "AG"), (tg_t, "TG")):
        ax.axvline(t, color="0.6", lw=0.8, ls="--")
        ax.text(
            t,
            1.0,
            lab,
            transform=ax.get_xaxis_transform(),
            ha="center",
            va="bottom",
            fontsize=7,
            color="0.4",
        )


def make_plots(
    c: dict[str, np.ndarray],
    out_dir: str | Path,
    *,
    ag_t: float,
    tg_t: float,
    title: str,
    ekf: bool,
    site_radius_m: float,
) -> dict[str, str]:
    """Write the figures into ``out_dir``; returns ``{key: file name}``.

    ``site_radius_m`` is the distance of the landing site from the Moon's centre; the
    altitude/downrange figure uses it to show altitude above the sphere through the site
    and surface-arc downrange, not the tangent-plane coordinates of L (which drop ~100 km
    below "ground" at PDI from curvature alone).
    """
    plt = _plt()
    out = Path(out_dir)
    files: dict[str, str] = {}
    t = c["t_s"]
    r = np.c_[c["r_L_x_m"], c["r_L_y_m"], c["r_L_z_m"]]
    ref = np.c_[c["ref_r_L_x_m"], c["ref_r_L_y_m"], c["ref_r_L_z_m"]]
    v = np.c_[c["v_L_x_m_s"], c["v_L_y_m_s"], c["v_L_z_m_s"]]
    vref = np.c_[c["ref_v_L_x_m_s"], c["ref_v_L_y_m_s"], c["ref_v_L_z_m_s"]]

    def save(fig, key: str, name: str) -> None:
        fig.suptitle(title, fontsize=9)
        save_figure_atomic(fig, out / name, dpi=110, bbox_inches="tight")
        plt.close(fig)
        files[key] = name

    # 3-D trajectory
    fig = plt.figure(figsize=(7, 5))
    ax = fig.add_subplot(111, projection="3d")
    ax.plot(r[:, 1] / 1e3, r[:, 0] / 1e3, r[:, 2] / 1e3, lw=1.2, label="true")
    ax.plot(ref[:, 1] / 1e3, ref[:, 0] / 1e3, ref[:, 2] / 1e3, lw=0.8, ls="--", label="plan")
    ax.set_xlabel("y_L east [km]")
    ax.set_ylabel("x_L south [km]")
    ax.set_zlabel("z_L up [km]")
    ax.legend(fontsize=8)
    save(fig, "trajectory_3d", "trajectory_3d.png")

    # altitude vs downrange (whole flight and the approach phase). In L the Moon's centre
    # is at (0, 0, -R_site): altitude = |r_L + R e_z| - R, downrange = R * central angle,
    # negative before the site along its east (y_L) axis for the reference approach.
    def alt_downrange(rr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rc = rr + np.array([0.0, 0.0, site_radius_m])
        horiz = np.hypot(rc[:, 0], rc[:, 1])
        alt = np.linalg.norm(rc, axis=1) - site_radius_m
        arc = site_radius_m * np.arctan2(horiz, rc[:, 2]) * np.sign(rr[:, 1])
        return alt, arc

    alt, arc = alt_downrange(r)
    alt_ref, arc_ref = alt_downrange(ref)
    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    axs[0].plot(arc / 1e3, alt / 1e3, label="true")
    axs[0].plot(arc_ref / 1e3, alt_ref / 1e3, ls="--", label="plan")
    axs[0].set_xlabel("surface downrange to the site [km]")
    axs[0].set_ylabel("altitude above the site sphere [km]")
    axs[0].legend(fontsize=8)
    ap = t >= ag_t - 1e-9
    axs[1].plot(r[ap, 1], r[ap, 2], label="true")
    axs[1].plot(ref[ap, 1], ref[ap, 2], ls="--", label="plan")
    axs[1].set_xlabel("downrange y_L [m]")
    axs[1].set_ylabel("altitude z_L [m]")
    axs[1].set_title("approach phase and descent", fontsize=9)
    save(fig, "altitude_downrange", "altitude_downrange.png")

    # thrust magnitude and direction
    fig, axs = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    axs[0].plot(t, c["thrust_cmd_N"], label="commanded")
    axs[0].plot(t, c["thrust_true_N"], ls="--", label="actual")
    axs[0].set_ylabel("thrust [N]")
    axs[0].legend(fontsize=8)
    for i, (lab, col) in enumerate((("x (south)", "C0"), ("y (east)", "C1"), ("z (up)", "C2"))):
        key = "xyz"[i]
        axs[1].plot(t, c[f"thrust_dir_L_{key}"], color=col, label=f"actual {lab}")
        axs[1].plot(t, c[f"cmd_dir_L_{key}"], color=col, ls=":", label=f"commanded {lab}")
    axs[1].set_ylabel("thrust axis in L [-]")
    axs[1].set_xlabel("t [s]")
    axs[1].legend(fontsize=7, ncol=3)
    for a in axs:
        _phase_lines(a, c, ag_t, tg_t)
    save(fig, "thrust", "thrust.png")

    # commanded vs actual attitude (thrust-axis elevation and azimuth in L) and error
    def elaz(prefix: str):
        x, y, z = c[f"{prefix}_L_x"], c[f"{prefix}_L_y"], c[f"{prefix}_L_z"]
        return np.degrees(np.arctan2(z, np.hypot(x, y))), np.degrees(np.arctan2(y, -x))

    el_t, az_t = elaz("thrust_dir")
    el_c, az_c = elaz("cmd_dir")
    fig, axs = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    axs[0].plot(t, el_t, label="actual")
    axs[0].plot(t, el_c, ls="--", label="commanded")
    axs[0].set_ylabel("thrust elevation [deg]")
    axs[0].legend(fontsize=8)
    axs[1].plot(t, az_t, label="actual")
    axs[1].plot(t, az_c, ls="--", label="commanded")
    axs[1].set_ylabel("azimuth from north [deg]")
    axs[2].semilogy(t, np.maximum(c["att_err_deg"], 1e-6))
    axs[2].set_ylabel("attitude error [deg]")
    axs[2].set_xlabel("t [s]")
    for a in axs:
        _phase_lines(a, c, ag_t, tg_t)
    save(fig, "attitude", "attitude.png")

    # tracking errors (truth - plan)
    fig, axs = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for i, lab in enumerate(("x", "y", "z")):
        axs[0].plot(t, r[:, i] - ref[:, i], label=lab)
        axs[1].plot(t, v[:, i] - vref[:, i], label=lab)
    axs[0].set_ylabel("position - plan [m]")
    axs[1].set_ylabel("velocity - plan [m/s]")
    axs[1].set_xlabel("t [s]")
    axs[0].legend(fontsize=8)
    for a in axs:
        _phase_lines(a, c, ag_t, tg_t)
    save(fig, "tracking_errors", "tracking_errors.png")

    if ekf:
        fig, axs = plt.subplots(3, 2, figsize=(11, 7.5))
        mbp = t < ag_t
        apm = t >= ag_t
        for i, lab in enumerate(("x", "y", "z")):
            e = c[f"est_err_{lab}_m"]
            s3 = 3.0 * c[f"sigma_{lab}_m"]
            for j, m in enumerate((mbp, apm)):
                ax = axs[i, j]
                ax.plot(t[m], e[m], lw=0.8, label="error")
                ax.plot(t[m], s3[m], "k", lw=0.8, label="3 sigma")
                ax.plot(t[m], -s3[m], "k", lw=0.8)
                ax.set_ylabel(f"{lab}_L error [m]")
        # the AP panels: scale to the converged envelope (the AG switch starts from the
        # MBP covariance, tens of metres, for a second)
        late = t >= ag_t + 2.0
        if late.any():
            for i, lab in enumerate(("x", "y", "z")):
                lim = 1.5 * float(np.nanmax(3.0 * c[f"sigma_{lab}_m"][late]))
                lim = max(lim, 1.2 * float(np.nanmax(np.abs(c[f"est_err_{lab}_m"][late]))))
                if np.isfinite(lim) and lim > 0:
                    axs[i, 1].set_ylim(-lim, lim)
        axs[0, 0].set_title("main braking phase", fontsize=9)
        axs[0, 1].set_title("approach phase and descent", fontsize=9)
        axs[0, 0].legend(fontsize=7)
        axs[2, 0].set_xlabel("t [s]")
        axs[2, 1].set_xlabel("t [s]")
        save(fig, "ekf_errors", "ekf_errors.png")

    fig, axs = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    axs[0].plot(t, c["throttle"])
    axs[0].set_ylabel("throttle [-]")
    axs[1].plot(t, c["mass_true_kg"], label="true")
    axs[1].plot(t, c["mass_fsw_kg"], ls="--", label="on-board")
    axs[1].set_ylabel("mass [kg]")
    axs[1].set_xlabel("t [s]")
    axs[1].legend(fontsize=8)
    for a in axs:
        _phase_lines(a, c, ag_t, tg_t)
    save(fig, "throttle_mass", "throttle_mass.png")
    return files
