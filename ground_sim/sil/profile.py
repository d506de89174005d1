"""Where the wall time of a SIL flight goes: cProfile self time grouped by component.

Components (by the file of each profiled function): ``truth`` (ground_sim dynamics,
environment, sensors, actuators, integrator, truth model; the compiled RK4 loop is inside
them), ``navigation`` (flightsw.navigation), ``control`` (flightsw.control, scheduler,
attitude library), ``guidance`` (flightsw.guidance and the solver packages), ``harness``
(ground_sim.sil: bridges, recording), ``numpy/other``.
"""

from __future__ import annotations

import cProfile
import pstats

_RULES = (
    ("guidance", ("flightsw/guidance", "ecos", "clarabel", "scipy/sparse", "flight_software")),
    ("navigation", ("flightsw/navigation",)),
    (
        "control",
        (
            "flightsw/control",
            "flightsw/scheduler",
            "flightsw/attitude",
            "flightsw/interface",
            "flightsw/vehicle",
        ),
    ),
    ("harness", ("ground_sim/sil", "ground_sim/report")),
    ("truth", ("ground_sim/",)),
)


def component_of(filename: str) -> str:
    f = filename.replace("\\", "/")
    for name, keys in _RULES:
        if any(k in f for k in keys):
            return name
    return "numpy/other"


def profile_call(fn, *args, **kwargs):
    """Run ``fn`` under cProfile; returns ``(result, shares)`` where ``shares`` maps a
    component to ``{"self_s", "share"}`` and ``"top"`` lists the 12 costliest functions."""
    prof = cProfile.Profile()
    prof.enable()
    try:
        result = fn(*args, **kwargs)
    finally:
        prof.disable()
    stats = pstats.Stats(prof)
    total = sum(v[2] for v in stats.stats.values()) or 1.0
    comp: dict[str, float] = {}
    for (file, _line, _name), (_cc, _nc, tt, _ct, _) in stats.stats.items():
        comp[component_of(file)] = comp.get(component_of(file), 0.0) + tt
    shares = {
        k: {"self_s": v, "share": v / total} for k, v in sorted(comp.items(), key=lambda kv: -kv[1])
    }
    top = []
    for (file, line, name), (_cc, nc, tt, _ct, _) in sorted(
        stats.stats.items(), key=lambda kv: -kv[1][2]
    )[:12]:
        short = "/".join(file.replace("\\", "/").split("/")[-2:])
        top.append(
            {"function": f"{short}:{line}({name})", "calls": nc, "self_s": tt, "share": tt / total}
        )
    return result, {"components": shares, "top": top, "profiled_s": total}
