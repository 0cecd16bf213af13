"""The trajectory type: sampling in time and arc length, wheel speeds, extrema, CSV."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings

from planmpc.loader import load_problem
from planmpc.planning import plan_heuristic
from planmpc.planning.ruckig_profile import plan_ruckig
from planmpc.planning.trajectory import CSV_HEADER, Trajectory

from .strategies import problems


@pytest.fixture(scope="module")
def fig4():
    problem = load_problem("paper-fig4")
    return problem, plan_heuristic(problem).trajectory


def test_time_and_arc_length_are_inverse(fig4):
    problem, traj = fig4
    t = np.linspace(0, traj.duration, 501)
    s = traj.at_time(t).s
    moving = traj.at_time(t).v > 1e-6
    np.testing.assert_allclose(traj.time_at_s(s)[moving], t[moving], atol=1e-9)
    np.testing.assert_allclose(traj.at_s(problem.path.boundaries).s, problem.path.boundaries, atol=1e-9)


def test_samples_follow_the_path_and_the_wheels(fig4):
    problem, traj = fig4
    smp = traj.sample(0.005)
    pts = problem.path.at(smp.s)
    np.testing.assert_allclose(smp.x, pts.x)
    np.testing.assert_allclose(smp.omega, smp.v * pts.curvature)
    r, half = problem.robot.wheel_radius, problem.robot.track / 2
    # corrected eqs. 5-6: u = (w_r + w_l) R / 2, r = (w_r - w_l) R / T
    np.testing.assert_allclose((smp.omega_r + smp.omega_l) * r / 2, smp.v, atol=1e-12)
    np.testing.assert_allclose((smp.omega_r - smp.omega_l) * r / (2 * half), smp.omega, atol=1e-12)
    # speed integrates to position along the path
    assert np.trapezoid(smp.v, smp.t) == pytest.approx(problem.path.length, rel=1e-4)
    assert smp.t[-1] == pytest.approx(traj.duration) and smp.s[-1] == pytest.approx(problem.path.length)


def test_omega_steps_at_line_arc_junctions(fig4):
    problem, traj = fig4
    # 1.5 m/s into and out of the R 0.75 arc: the yaw rate jumps by +-2 rad/s
    np.testing.assert_allclose(traj.omega_steps(), [2.0, -2.0])


@given(problems(max_sections=5))
@settings(max_examples=60)
def test_extrema_match_dense_sampling(problem):
    plan = plan_ruckig(problem)
    assume(plan.ok)
    traj = plan.trajectory
    ext = traj.extrema()
    smp = traj.sample(traj.duration / 20000)
    assert ext["v"] == pytest.approx(np.max(smp.v), rel=1e-3, abs=1e-6)
    assert ext["v"] >= np.max(smp.v) - 1e-9
    assert ext["a"] >= np.max(np.abs(smp.a)) - 1e-9
    assert ext["omega"] >= np.max(np.abs(smp.omega)) - 1e-9


def test_rejects_segments_across_section_boundaries(fig4):
    problem, _ = fig4
    with pytest.raises(ValueError, match="straddles"):
        Trajectory.from_constant_acceleration(problem.path, 0.5, 0.1, [3.0], [1.0], [1.0], [2.0])


def test_csv_export(tmp_path, fig4):
    _, traj = fig4
    f = traj.to_csv(tmp_path / "traj.csv", dt=0.05)
    rows = list(csv.reader(f.open()))
    assert tuple(rows[0]) == CSV_HEADER
    assert len(rows) - 1 == math.ceil(traj.duration / 0.05 - 1e-9) + 1
    last = dict(zip(rows[0], map(float, rows[-1])))
    assert last["t_s"] == pytest.approx(traj.duration, abs=1e-6)
    assert last["v_m_per_s"] == pytest.approx(0.0, abs=1e-9)
