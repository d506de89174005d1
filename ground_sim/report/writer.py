"""Write a flight's output directory: ``timeseries.csv`` (+ ``timeseries_columns.json``),
``summary.json``, the plots and a one-page ``report.md`` linking them."""

from __future__ import annotations

from pathlib import Path

from ground_sim.report.atomic import write_json_atomic, write_text_atomic
from ground_sim.report.plots import make_plots
from ground_sim.report.summary import THESIS
from ground_sim.report.timeseries import write_columns_doc, write_csv


def _f(v, fmt: str = ".3f") -> str:
    if v is None:
        return "-"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(format(x, fmt) for x in v) + "]"
    return format(v, fmt)


def report_markdown(summary: dict, files: dict[str, str]) -> str:
    s = summary
    req = s["requirements"]
    ck = s.get("requirement_checks", {})
    ok = {True: "yes", False: "**NO**"}
    lines = [
        f"# SIL flight: {s['scenario']} ({s['navigation']} navigation, {s['solver']})",
        "",
        f"Truth: gravity degree {s['gravity_degree']} (AP {s['gravity_degree_ap']}), "
        f"rotation {s['rotation']}, third bodies {', '.join(s['third_bodies']) or 'none'}, "
        f"seed {s['seed']}; guidance dt {s['mbp_dt_s']:g} s (MBP) / {s['ap_dt_s']:g} s (AP). "
        f"Wall time {s['wall_time_s']:.1f} s.",
        "",
        "## Errors (L frame: x south, y east, z up)",
        "",
        "| where | position [m] | velocity [m/s] |",
        "|---|---|---|",
        f"| AG (eq. 2.7) | {_f(s.get('ag_position_error_m'))} | "
        f"{_f(s.get('ag_velocity_error_m_s'), '.4f')} |",
        f"| TG (eq. 2.8) | {_f(s.get('tg_position_error_m'))} | "
        f"{_f(s.get('tg_velocity_error_m_s'), '.4f')} |",
        f"| touchdown | {_f(s.get('touchdown_position_error_m'))} | "
        f"{_f(s.get('touchdown_velocity_error_m_s'), '.4f')} (vs 1.5 m/s down) |",
        "",
        "## Touchdown against Table 2.3",
        "",
        "| quantity | value | limit | met |",
        "|---|---|---|---|",
        f"| position [m] | {_f(s.get('touchdown_position_error_m'))} | {req['position_m']} | "
        f"{ok.get(ck.get('position'), '-')} |",
        f"| velocity error [m/s] | {_f(s.get('touchdown_velocity_error_m_s'))} | "
        f"{req['velocity_m_s']} | {ok.get(ck.get('velocity'), '-')} |",
        f"| attitude error [deg] | {_f(s.get('touchdown_attitude_error_deg'))} | "
        f"{req['attitude_deg']} | {ok.get(ck.get('attitude'), '-')} |",
        f"| body rate [deg/s] | {_f(s.get('touchdown_rate_deg_s'))} | {req['rate_deg_s']} | "
        f"{ok.get(ck.get('rate'), '-')} |",
        "",
        f"**Requirements met: {ok[bool(s['requirements_met'])]}**",
        "",
        "## Budget",
        "",
        f"- propellant PDI -> touchdown {_f(s['propellant_kg'], '.2f')} kg; PDI -> TG "
        f"{_f(s.get('propellant_to_tg_kg'), '.2f')} kg (thesis Table 7.1: "
        f"{THESIS['table_7_1_reference']['propellant_kg']} kg to TG); planned "
        f"{_f(s['planned_propellant_kg'], '.2f')} kg",
        f"- delta-V {_f(s['delta_v_m_s'], '.2f')} m/s; attitude control effort "
        f"{_f(s['attitude_control_effort_Nms'], '.0f')} N m s",
        "",
        "## Guidance solves",
        "",
        "| phase | status | passes | solver time [s] | wall [s] | delta-V [m/s] "
        "| propellant [kg] | flown |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for g in s["guidance_solves"]:
        lines.append(
            f"| {g['phase']} | {g['status']} | {g['passes']} | {g['solve_time_s']:.3f} | "
            f"{g['wall_time_s']:.3f} | {_f(g['cost_m_s'], '.2f')} | "
            f"{_f(g['propellant_kg'], '.2f')} | "
            f"{'yes' if g['used'] else 'no'} |"
        )
    lines += ["", "## Files", ""]
    lines.append(
        "- [summary.json](summary.json), [timeseries.csv](timeseries.csv) "
        "([columns and units](timeseries_columns.json))"
    )
    for key, name in files.items():
        lines.append(f"- {key.replace('_', ' ')}: [{name}]({name})")
    lines.append("")
    for key, name in files.items():
        lines.append(f"![{key}]({name})")
    lines.append("")
    return "\n".join(lines)


def write_report(record, summary: dict, out_dir: str | Path, *, plots: bool = True) -> dict:
    """Write every output of a flight into ``out_dir``; returns ``{kind: path}``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "timeseries": str(write_csv(out / "timeseries.csv", record.columns)),
        "columns": str(write_columns_doc(out / "timeseries_columns.json")),
        "summary": str(write_json_atomic(out / "summary.json", summary)),
    }
    files: dict[str, str] = {}
    if plots and len(record.columns["t_s"]) > 1:
        title = (
            f"{summary['scenario']}: {summary['navigation']} navigation, gravity degree "
            f"{summary['gravity_degree']}/{summary['gravity_degree_ap']}, rotation "
            f"{summary['rotation']}, third bodies {','.join(summary['third_bodies']) or 'none'}"
        )
        files = make_plots(
            record.columns,
            out,
            ag_t=record.ag_tick / record.tick_rate_hz,
            tg_t=record.tg_tick / record.tick_rate_hz,
            title=title,
            ekf=summary["navigation"] == "ekf",
            site_radius_m=record.scenario.moon.surface_radius_m
            + record.scenario.landing_site.altitude_m,
        )
    paths.update({k: str(out / v) for k, v in files.items()})
    paths["report"] = str(write_text_atomic(out / "report.md", report_markdown(summary, files)))
    return paths
