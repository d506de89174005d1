"""Regression tests for the guidance review (iteration criterion, check failures, flight rules)."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np

from flightsw.guidance.iteration import PointingSchedule, solve_successive
from flightsw.guidance.solver import PassResult, Trajectory
from flightsw.guidance.status import SolveStatus

N_TOY = 4


def _toy_traj() -> Trajectory:
    """A trajectory with thrust along +z (meets any pointing margin about +z)."""
    z = np.zeros((N_TOY, 3))
    z[:, 2] = 1.0
    return Trajectory(
        t_s=np.arange(N_TOY + 1.0),
        r_m=np.zeros((N_TOY + 1, 3)),
        v_m_s=np.zeros((N_TOY + 1, 3)),
        mass_kg=np.ones(N_TOY + 1),
        tau_m_s2=z,
        sigma_m_s2=np.ones(N_TOY),
        thrust_N=z,
    )


class _ScriptedSolver:
    """Returns OK passes with the scripted costs [m/s]; records theta of each call."""

    def __init__(self, costs):
        self.costs = list(costs)
        self.thetas = []

    def solve(self, data):
        self.thetas.append(data.pointing_max_rad)
        cost = self.costs[len(self.thetas) - 1]
        return PassResult(SolveStatus.OK, cost_m_s=cost, trajectory=_toy_traj())


def _toy_data():
    axes = np.zeros((N_TOY, 3))
    axes[:, 2] = 1.0
    return SimpleNamespace(pointing_axes=axes, pointing_max_rad=math.pi)


def test_convergence_needs_two_passes_at_the_final_pointing_margin():
    # the AP's numbers before the fix: pass 1 (no pointing) 160.0617, pass 2 (final) 160.1363
    # were compared with each other and declared converged after one g(r_k) update
    solver = _ScriptedSolver([160.061684, 160.136337, 160.136341, 160.136341])
    updates = []
    res = solve_successive(
        solver,
        _toy_data(),
        lambda d, t: updates.append(1),
        cost_tolerance_m_s=1.0,
        max_passes=10,
        pointing=PointingSchedule(final_rad=math.radians(20.0)),
    )
    assert res.converged and res.status is SolveStatus.OK
    assert len(res.passes) == 3
    final = math.radians(20.0)
    assert solver.thetas == [math.pi, final, final]
    assert res.thetas_rad[-2:] == [final, final]
    assert len(updates) == 2  # the nominal g(r_k) was refreshed twice


def test_no_pointing_keeps_the_thesis_criterion_pass_2_against_pass_1():
    solver = _ScriptedSolver([100.0, 100.5, 100.4])
    res = solve_successive(
        solver, _toy_data(), lambda d, t: None, cost_tolerance_m_s=1.0, max_passes=10
    )
    assert res.converged and len(res.passes) == 2


def test_unconverged_at_max_passes_is_flagged_not_ok_silently():
    solver = _ScriptedSolver([100.0, 90.0, 80.0, 70.0])
    updates = []
    res = solve_successive(
        solver,
        _toy_data(),
        lambda d, t: updates.append(1),
        cost_tolerance_m_s=1e-3,
        max_passes=4,
    )
    assert not res.converged
    assert res.status is SolveStatus.OK  # the last pass itself is a checked optimum
    assert len(res.passes) == 4
    assert "not converged" in res.message
    assert len(updates) == 3  # no update after the last pass: data = the returned problem


def test_cli_reports_an_unconverged_phase(tmp_path, capsys):
    from flightsw.cli import main
    from flightsw.mission.scenario import reference_scenario_path

    text = reference_scenario_path().read_text()
    # one MBP pass cannot meet the cost criterion (it needs a previous pass)
    marker = "[guidance.mbp]"
    head, tail = text.split(marker, 1)
    first, rest = tail.split("max_passes = 10", 1)
    p = tmp_path / "scenario.toml"
    p.write_text(head + marker + first + "max_passes = 1" + rest)
    code = main(["guidance", "solve", str(p), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0
    assert doc["converged"] is False
    assert doc["phases"]["mbp"]["converged"] is False
    assert "not converged" in doc["phases"]["mbp"]["message"]
    assert doc["phases"]["ap"]["converged"] is True
    code = main(["guidance", "solve", str(p)])
    out = capsys.readouterr().out
    assert "NOT converged" in out


def _mars():
    from flightsw.guidance.standalone import load_standalone, mars_case_path, standalone_problem
    from flightsw.mission.schema import read_toml

    return standalone_problem(load_standalone(read_toml(str(mars_case_path()))))


def test_failed_check_returns_no_trajectory_and_no_cost():
    from flightsw.guidance.solver import GuidanceSolver

    st, data = _mars()
    # a negative tolerance makes every check fail: the solver's OK must not leak through
    res = GuidanceSolver(st, check_tolerance=-1.0).solve(data)
    assert res.status is SolveStatus.NUMERIC
    assert res.trajectory is None and math.isnan(res.cost_m_s)
    assert res.check is not None and not res.check.ok
    assert "check failed" in res.message
    ok = GuidanceSolver(st).solve(data)
    assert ok.status is SolveStatus.OK and ok.trajectory is not None
