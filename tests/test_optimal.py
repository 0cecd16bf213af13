"""The traction-aware optimal profile: the issue's must-shows and the plan's bookkeeping."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings

from planmpc.geometry import ArcSpec, LineSpec, build_path
from planmpc.loader import bundled_problems, load_problem
from planmpc.planning import PlanStatus, plan_heuristic
from planmpc.planning.optimal import plan_optimal
from planmpc.planning.violations import check_profile
from planmpc.problem import PathSpec, Problem
from planmpc.robot import Motor
from planmpc.surface import Patch, Surface

from .problems import S_CURVE_ICE
from .strategies import problems

BUNDLED = sorted(bundled_problems())
GRIPPY = Surface(mu=5.0)
ICE = Surface(mu=0.15)


@pytest.mark.parametrize("name", BUNDLED)
def test_on_a_grippy_floor_the_optimum_is_the_heuristic(name):
    problem = dataclasses.replace(load_problem(name), surface=GRIPPY)
    opt, heur = plan_optimal(problem), plan_heuristic(problem)
    assert opt.ok and heur.ok
    assert opt.total_time == pytest.approx(heur.total_time, rel=5e-3)
    assert opt.total_time >= heur.total_time * (1 - 1e-9)  # the grid cannot beat the continuous optimum


@given(problem=problems(max_sections=6))
@settings(max_examples=25)
def test_grippy_random_problems_match_the_heuristic(problem):
    """Traction and motors never bind: same limits, so same time (or both infeasible)."""
    strong = dataclasses.replace(problem.robot, motor=Motor(voltage_max=500.0, current_max=1e4))
    problem = dataclasses.replace(problem, surface=GRIPPY, robot=strong)
    heur = plan_heuristic(problem)
    opt = plan_optimal(problem, grid=max(600, 60 * len(problem.path)))
    assert opt.status is heur.status
    if heur.ok:
        assert opt.total_time == pytest.approx(heur.total_time, rel=5e-3)


@pytest.mark.parametrize("name", BUNDLED)
def test_on_ice_the_heuristic_slips_and_the_optimum_does_not(name):
    problem = dataclasses.replace(load_problem(name), surface=ICE)
    heur, opt = plan_heuristic(problem), plan_optimal(problem)
    assert heur.ok and opt.ok
    h, o = check_profile(problem, heur.trajectory), check_profile(problem, opt.trajectory)
    assert h.friction_use_max > 1.0
    assert o.friction_use_max <= 1.0 + 1e-3
    assert max(o.violations.values()) <= 1e-3
    assert opt.total_time > heur.total_time


def test_castor_drag_that_vanishes_at_standstill_is_respected():
    """Rolling, the castor's drag helps braking; at standstill it is gone, and the last instant must still grip."""
    base = load_problem("paper-fig4")
    robot = dataclasses.replace(base.robot, castor_rolling_resistance=0.05)
    problem = dataclasses.replace(base, surface=ICE, robot=robot)
    check = check_profile(problem, plan_optimal(problem).trajectory)
    assert check.friction_use_max <= 1.0 + 1e-3 and max(check.violations.values()) <= 1e-3


def test_a_low_friction_patch_slows_the_profile_around_the_patch_only():
    base = load_problem("paper-fig4")
    patch = Patch(4.2, 4.9, 0.1)  # inside the 90 degree arc (s from 4 to 5.18 m)
    # The same patch at the floor's friction: identical physics, and the same grid as the wet one.
    dry = dataclasses.replace(base, surface=Surface(0.8, (dataclasses.replace(patch, mu=0.8),)))
    wet = dataclasses.replace(base, surface=Surface(0.8, (patch,)))
    a, b = plan_optimal(dry), plan_optimal(wet)
    s = np.linspace(0.0, base.path.length, 4001)
    v_dry, v_wet = a.trajectory.at_s(s).v, b.trajectory.at_s(s).v
    assert np.all(v_wet <= v_dry + 1e-9)
    slower = v_dry - v_wet > 1e-6
    inside = (s > patch.s_start) & (s < patch.s_end)
    assert np.all(slower[inside])
    # braking into it and accelerating out of it take at most v_max^2 / (2 a_max) either side
    reach = base.limits.v_max**2 / (2 * base.limits.a_max) + 0.01
    near = (s > patch.s_start - reach) & (s < patch.s_end + reach)
    assert not np.any(slower[~near])
    assert b.total_time > a.total_time


def icy_start(v_start: float) -> Problem:
    spec = PathSpec(v_start=v_start, sections=(ArcSpec(radius=1.0, turn=1.5), LineSpec(length=3.0)))
    return Problem("icy-start", spec, build_path((0, 0), 0.0, spec.sections), surface=ICE)


def test_start_faster_than_friction_allows_is_infeasible_with_a_reason():
    assert plan_heuristic(icy_start(1.5)).ok  # the heuristic does not know about friction
    plan = plan_optimal(icy_start(1.5))
    assert plan.status is PlanStatus.INFEASIBLE
    assert "v_start 1.5 m/s exceeds the highest admissible speed" in plan.message
    assert plan.trajectory is None and np.isfinite(plan.solve_ms)
    assert plan_optimal(icy_start(0.8)).ok


def test_sections_and_trajectory_agree_with_the_grid():
    problem = load_problem(S_CURVE_ICE)
    plan = plan_optimal(problem, grid=800)
    traj = plan.trajectory
    assert plan.info["grid"] == 800 and plan.info["solver"] == "fast"
    sec = plan.sections
    np.testing.assert_allclose(sec.d_accel + sec.d_cruise + sec.d_decel, problem.path.section_lengths, rtol=1e-9)
    assert float(np.sum(sec.durations)) == pytest.approx(traj.duration, rel=1e-9)
    np.testing.assert_allclose(traj.at_s(problem.path.boundaries).v, plan.junction_v, atol=1e-9)
    np.testing.assert_allclose(sec.v_entry, plan.junction_v[:-1], atol=1e-12)
    # the icy arcs cruise at their cornering speed, the straights reach v_max
    assert np.all(sec.v_peak[::2][1:-1] == pytest.approx(problem.limits.v_max))
    arcs = sec.curvature != 0
    assert np.all(sec.t_cruise[arcs] > 0.9 * sec.durations[arcs])
    ext = traj.extrema()
    assert ext["a"] <= problem.limits.a_max + 1e-9 and ext["v"] <= problem.limits.v_max + 1e-9


def test_a_callers_constraint_is_kept_by_both_solvers_and_the_checker():
    """plan_optimal(extra_constraints=...): a caller's speed limit on one section binds in both solvers,
    which agree, and the checker measures it; a held ExactSolver builds its program once."""
    from planmpc.planning.constraints import SpeedCap
    from planmpc.planning.optimal import OptimalSetup
    from planmpc.planning.optimal_exact import ExactSolver

    class SlowSection(SpeedCap):
        name = "slow_section"

        def b_cap(self):
            return np.where(self.pieces.section == 2, 0.5**2, np.inf)

        def usage(self, dense):
            return np.where(dense.section == 2, dense.v / 0.5, 0.0)

    problem = load_problem("paper-fig4")
    plain = plan_optimal(problem, 200)
    fast = plan_optimal(problem, 200, extra_constraints=[SlowSection])
    solver = ExactSolver()
    exact = plan_optimal(problem, 200, "exact", extra_constraints=[SlowSection], exact_solver=solver)
    again = plan_optimal(problem, 200, "exact", extra_constraints=[SlowSection], exact_solver=solver)
    assert fast.ok and exact.ok and again.ok
    assert exact.info["build_ms"] > 0.0 and again.info["build_ms"] == 0.0
    assert fast.trajectory.duration > plain.trajectory.duration + 0.1
    assert exact.trajectory.duration == pytest.approx(fast.trajectory.duration, rel=2e-3)
    lo, hi = problem.path.boundaries[2], problem.path.boundaries[3]
    s = np.linspace(lo + 1e-6, hi - 1e-6, 200)
    assert np.max(fast.trajectory.at_s(s).v) <= 0.5 + 1e-6
    assert np.max(plain.trajectory.at_s(s).v) > 0.6  # the limit is what slows it there
    constraints = OptimalSetup.build(problem, 200, [SlowSection]).constraints
    check = check_profile(problem, fast.trajectory, constraints)
    assert check.usage_max["slow_section"] == pytest.approx(1.0, abs=1e-6)
    assert check_profile(problem, plain.trajectory, constraints).violations["slow_section"] > 0.1
