"""The clairvoyant error bounds: hand-checkable cases, the two models' relation, validity against real runs."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from planmpc.clairvoyant import BoundOptions, BoundStatus, EntryState, clairvoyant_bound, pointmass_bound
from planmpc.clairvoyant.entry import entry_from_run
from planmpc.clairvoyant.window import GRID_SIZES, build_window, grid_size, patch_groups
from planmpc.control.registry import nominal_floor_plan
from planmpc.loader import load_problem
from planmpc.quasistatic import GRAVITY, friction_use, wheel_forces

from .problems import problem_from_toml, s_curve_on_ice


def _line_arc_line(radius: float, turn: float, patch: tuple[float, float, float] | None, extra: str = "") -> str:
    p = "" if patch is None else f"[[surface.patches]]\ns = [{patch[0]!r}, {patch[1]!r}]\nmu = {patch[2]!r}\n"
    return f"""
name = "line-arc-line"
{extra}
[[path.sections]]
type = "line"
length = 3.0
[[path.sections]]
type = "arc"
radius = {radius!r}
turn_deg = {turn!r}
[[path.sections]]
type = "line"
length = 5.0
[surface]
mu = 0.8
{p}"""


def test_dry_floor_has_no_patch_and_a_null_value():
    problem = problem_from_toml(_line_arc_line(2.0, 90.0, None, "[path]"))
    for res in (clairvoyant_bound(problem), pointmass_bound(problem)):
        assert res.status is BoundStatus.NO_PATCH
        assert res.value is None
        d = res.as_dict(arrays=True)
        assert d["value"] is None and d["status"] == "no_patch"
        json.dumps(d, allow_nan=False)


def test_patch_as_grippy_as_the_floor_costs_nothing():
    arc_end = 3.0 + 2.0 * math.pi / 2
    problem = problem_from_toml(_line_arc_line(2.0, 90.0, (3.0, arc_end, 0.8), "[path]"))
    robot, pm = clairvoyant_bound(problem), pointmass_bound(problem)
    assert robot.solved and pm.solved
    assert abs(robot.value) < 1e-4
    assert abs(pm.value) < 1e-4
    # The window: from the patch to 4 m past it, the grid on a size of the ladder.
    assert robot.s_start == pytest.approx(3.0)
    assert robot.s_end == pytest.approx(arc_end + 4.0)
    assert robot.intervals in GRID_SIZES


def test_ice_on_a_straight_crossed_at_constant_speed_costs_nothing():
    problem = problem_from_toml(
        """
name = "straight-ice"
[path]
v_start = 1.5
v_end = 1.5
[[path.sections]]
type = "line"
length = 12.0
[limits]
v_max = 1.5
[surface]
mu = 0.8
[[surface.patches]]
s = [4.0, 8.0]
mu = 0.15
"""
    )
    robot, pm = clairvoyant_bound(problem), pointmass_bound(problem)
    assert robot.solved and pm.solved
    assert robot.entry_speed == pytest.approx(1.5)
    assert abs(robot.value) < 1e-4
    assert abs(pm.value) < 1e-4


def _capacity_by_bisection(problem, v: float, mu: float) -> float:
    """The steady cornering capacity c (friction use 1 at a_y = c mu g), by its own bisection on friction_use."""
    lo, hi = 0.0, mu * GRAVITY
    for _ in range(80):
        a_y = 0.5 * (lo + hi)
        f = wheel_forces(problem.robot, problem.robot.mass_properties, v, 0.0, a_y / v**2)
        lo, hi = (a_y, hi) if float(friction_use(f, mu)) <= 1.0 else (lo, a_y)
    return lo / (mu * GRAVITY)


def test_half_turn_on_ice_entered_too_fast_gives_the_circle_it_can_hold():
    """Ice (mu 0.15) from the entry of a 180 degree arc of radius R = 1 m taken at v = 1.5 m/s, a_max tiny.

    At best the robot turns on the circle of radius rho = v^2 / (c mu g) it can hold (c from a bisection
    on friction_use), so at the end of the half turn it is 2 (rho - R) outside; its yaw rate at the arc
    entry is free between the line's and the arc's (the plan steps there), so there is no transient.
    a_max = 1e-4 m/s^2 over the half turn (T = pi rho / v) can slow it by at most a_max T, which shrinks
    the answer to at least 2 (rho_min - R); 1 mm more covers the grid (values converge to 0.5 mm).

    The no-slip robot and the point mass (same capacity) give it. The free-sliding relaxation may do
    better than any no-slip motion: it gives 4 % less (it slides the axle outwards and keeps the body
    yawed out, which points more of the tyre forces across its velocity); the test holds it below.
    """
    radius, v, mu = 1.0, 1.5, 0.15
    arc_end = 3.0 + math.pi * radius
    # a_max is below the problem files' documented range (0.01 m/s^2): set on the parsed problem.
    loaded = problem_from_toml(_line_arc_line(radius, 180.0, (3.0, arc_end, mu), f"[path]\nv_start = {v}\nv_end = {v}"))
    problem = dataclasses.replace(loaded, limits=dataclasses.replace(loaded.limits, a_max=1e-4))
    c = _capacity_by_bisection(problem, v, mu)
    assert 0.6 < c < 0.75  # the castor carries load but no side force; the yaw moment needs traction
    rho = v * v / (c * mu * GRAVITY)
    assert rho > radius
    t_turn = math.pi * rho / v
    rho_min = (v - 1e-4 * t_turn) ** 2 / (c * mu * GRAVITY)
    upper, lower = 2.0 * (rho - radius), 2.0 * (rho_min - radius)
    pm = pointmass_bound(problem)
    no_slip = clairvoyant_bound(problem, options=BoundOptions(sideslip="none"))
    free = clairvoyant_bound(problem)
    for res in (pm, no_slip):
        assert res.solved
        assert lower - 1e-3 <= res.value <= upper + 1e-3
    assert free.solved
    assert 0.9 * upper < free.value < lower  # sliding helps, by a few per cent (see the docstring)


#: Generated S-curves with a positive bound (others are met with traction to spare: bound 0).
RELATION_SEEDS = (2, 3, 5, 9)


@pytest.mark.parametrize("seed", RELATION_SEEDS)
def test_free_sliding_robot_bound_is_at_most_the_point_mass_bound(seed):
    """Measured on every generated S-curve and the hand-checked half turn (tests above): the free-sliding robot
    does no worse than the point mass, 0-7 cm better. The point mass corners at c mu g in any direction of its
    velocity; the sliding robot may point both wheels' full circles anywhere (up to the axle's share of the
    weight, 0.75 mu g for the paper robot, above c = 0.69) and slide to use them."""
    problem = s_curve_on_ice(seed)
    plan = nominal_floor_plan(problem)
    robot, pm = clairvoyant_bound(problem, plan=plan), pointmass_bound(problem, plan=plan)
    assert robot.solved and pm.solved
    assert pm.value > 0.01  # a case where the floor costs something
    assert robot.value <= pm.value + 1e-3


def test_windows_and_grid():
    problem = load_problem("icy-arcs")
    assert len(patch_groups(problem, 4.0)) == 2  # the second and third icy arcs lie within 4 m of each other
    assert len(patch_groups(problem, 1.0)) == 3
    assert grid_size(1) == GRID_SIZES[0] and grid_size(GRID_SIZES[3] - 1) == GRID_SIZES[3]
    win = build_window(problem, nominal_floor_plan(problem).trajectory, BoundOptions())
    assert win is not None
    assert win.s[0] == pytest.approx(problem.surface.patches[0].s_start)
    assert np.max(win.ds) <= 0.05 + 1e-9
    # Every section and patch boundary inside the window is a node.
    cuts = [b for b in (*problem.path.boundaries, *problem.surface.breakpoints()) if win.s[0] < b < win.s[-1]]
    assert all(np.min(np.abs(win.s - b)) < 1e-9 for b in cuts)


def test_the_robot_solution_keeps_every_tyre_in_its_circle():
    problem = s_curve_on_ice(9)
    res = clairvoyant_bound(problem)
    assert res.solved
    # Re-evaluated by the numpy law, outside the program's CasADi rows.
    assert res.info["friction_use_max"] <= 1.0 + 1e-5
    assert res.info["motor_ratio_max"] <= 1.0 + 1e-5
    assert res.value == pytest.approx(float(np.max(np.abs(res.e))))


@pytest.mark.parametrize("name", ["paper-course", "icy-arcs", "oily-bend"])
def test_bound_is_below_the_combined_controllers_error_on_the_bundled_problems(name):
    """The issue's check on the bundled problems with patches (the full check, all four controllers, is in
    the README). Their patches are met with traction to spare, so a clairvoyant controller keeps them at 0."""
    from planmpc.sim.simulator import simulate

    problem = load_problem(name)
    plan = nominal_floor_plan(problem)
    options = BoundOptions(ds=0.1)
    bounds = [clairvoyant_bound(problem, plan=plan, options=options), pointmass_bound(problem, plan=plan, options=options)]
    run = simulate(problem, "combined", seed=0)
    for b in bounds:
        assert b.solved
        assert b.value <= run.error_max + 1e-3


def test_bound_from_a_runs_own_entry_state_is_below_its_error():
    """From the state a run had where its wheels met the ice, no controller does better than the bound."""
    from planmpc.sim.simulator import simulate

    problem = s_curve_on_ice(9)
    plan = nominal_floor_plan(problem)
    run = simulate(problem, "combined", seed=0)
    entry = entry_from_run(problem, run.log)
    assert entry is not None
    # The NMPC meets this patch inside a sharp corner much slower than the plan (it keeps alpha_max there).
    assert entry.speed < 0.9 * float(plan.trajectory.at_s(problem.surface.patches[0].s_start).v)
    for b in (clairvoyant_bound(problem, plan=plan, entry=entry), pointmass_bound(problem, plan=plan, entry=entry)):
        assert b.solved
        assert b.entry_speed == pytest.approx(entry.speed)
        assert b.value >= abs(entry.offset) - 1e-9
        assert b.value <= run.error_max + 1e-3


def test_entry_state_sets_the_start():
    problem = s_curve_on_ice(9)
    entry = EntryState(speed=1.0, yaw_rate=-0.5, offset=0.02, heading_error=0.01)
    res = clairvoyant_bound(problem, entry=entry, options=BoundOptions(ds=0.1))
    assert res.solved
    assert res.e[0] == pytest.approx(0.02)
    assert res.speed[0] == pytest.approx(1.0)
