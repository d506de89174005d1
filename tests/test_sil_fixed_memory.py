"""FlightSoftware: never imports ground_sim/codegen/cvxpy (import graph), fixed memory of
the whole flight software after warm-up (tracemalloc + buffer addresses), issue 6 item 6."""

from __future__ import annotations

import ast
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from flightsw.flight_software import FlightSoftware, FlightSoftwareConfig, InitialEstimate
from flightsw.interface import SensorPacket, SensorValid
from flightsw.mission import load_scenario
from flightsw.mission.geometry import pdi_state_I
from flightsw.navigation import NavFlags
from tests.test_control_fixed_memory import _buffers, _fill, _packets

SC = load_scenario()
FORBIDDEN = ("ground_sim", "codegen", "cvxpy", "cvxpygen")


def test_flight_software_import_graph_has_no_ground_side() -> None:
    code = (
        "import sys, flightsw.flight_software as f\n"
        "from flightsw.flight_software import FlightSoftware\n"
        f"bad = [m for m in sys.modules if m.split('.')[0] in {FORBIDDEN!r}]\n"
        "print(','.join(bad))\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == ""
    src = Path(__file__).parents[1] / "flightsw" / "flight_software.py"
    for node in ast.walk(ast.parse(src.read_text())):
        if isinstance(node, ast.ImportFrom | ast.Import):
            names = (
                [node.module] if isinstance(node, ast.ImportFrom) else [a.name for a in node.names]
            )
            for n in names:
                assert n is None or n.split(".")[0] not in FORBIDDEN, n


@pytest.mark.parametrize("navigation", ["ekf", "ideal"])
def test_flight_software_steps_allocate_nothing(navigation: str) -> None:
    fsw = FlightSoftware(FlightSoftwareConfig(SC, navigation=navigation))
    r0, v0 = pdi_state_I(SC)
    m0 = SC.vehicle.wet_mass_kg
    fsw.reset(InitialEstimate(r0, v0, np.array([0.0, 0.0, 0.0, 1.0]), m0))
    q0 = fsw.initial_attitude_cmd.copy()
    fsw.reset(InitialEstimate(r0, v0, q0, m0))
    assert len(fsw.guidance_solves()) == 2  # the second reset re-used the plans
    n_warm, n_meas = 1500, 3000
    r, f, w = _packets(n_warm + n_meas, fsw.loop, q0)
    pkt = SensorPacket()
    pkt.valid = SensorValid.IMU | SensorValid.STAR_TRACKER | SensorValid.VISUAL_NAV
    st = fsw.ideal_state

    def tick(t: int) -> None:
        _fill(pkt, t, q0, r, f, w)
        st["tick"] = t
        st["r_I_m"] = r[t]
        st["q_BI"] = q0
        fsw.step(pkt)

    for t in range(n_warm):
        tick(t)
    before = _buffers(fsw, path="fsw")
    assert len(before) > 80
    tracemalloc.start(5)
    try:
        snap0 = tracemalloc.take_snapshot()
        for t in range(n_warm, n_warm + n_meas):
            tick(t)
        snap1 = tracemalloc.take_snapshot()
    finally:
        tracemalloc.stop()
    flt = [tracemalloc.Filter(True, "*flightsw*")]
    diff = snap1.filter_traces(flt).compare_to(snap0.filter_traces(flt), "filename")
    growth = sum(d.size_diff for d in diff)
    assert growth <= 512, [str(d) for d in diff[:5]]
    assert _buffers(fsw, path="fsw") == before
    assert fsw.loop.scheduler.ticks_run == n_warm + n_meas
    if navigation == "ekf":
        assert fsw.loop.ekf.count(NavFlags.POS_ACCEPTED) > 0
