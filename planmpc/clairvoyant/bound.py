"""The public entry points: :func:`clairvoyant_bound` (robot model) and :func:`pointmass_bound`."""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from ..planning.result import VelocityPlan
from ..problem import Problem
from .result import BoundResult, BoundStatus
from .window import BoundOptions, Window, WindowError, build_window, patch_span

#: The default settings.
DEFAULT_OPTIONS = BoundOptions()


def _nominal_plan(problem: Problem) -> VelocityPlan:
    from ..control.registry import nominal_floor_plan

    return nominal_floor_plan(problem)


def _window(kind: str, problem: Problem, plan: VelocityPlan | None, options: BoundOptions) -> Window | BoundResult:
    """The window, or the result that says why there is no bound to compute."""
    if patch_span(problem) is None:
        return BoundResult(kind, BoundStatus.NO_PATCH, message="no friction patch on the path")
    plan = plan if plan is not None else _nominal_plan(problem)
    if not plan.ok or plan.trajectory is None:
        return BoundResult(kind, BoundStatus.FAILED, message=f"no nominal plan: {plan.status.value}: {plan.message}")
    try:
        win = build_window(problem, plan.trajectory, options)
    except WindowError as exc:
        return BoundResult(kind, BoundStatus.FAILED, message=str(exc))
    assert win is not None
    return win


def _duration(ds: np.ndarray, s_dot: np.ndarray) -> float:
    """Time (s) over the grid with the progress speed ds/dt at the nodes (trapezoid in 1 / s_dot)."""
    inv = 1.0 / np.maximum(s_dot, 1e-9)
    return float(np.sum(0.5 * ds * (inv[:-1] + inv[1:])))


def _finish(
    kind: str,
    win: Window,
    raw: dict,
    speed: np.ndarray,
    s_dot: np.ndarray,
    extra: Callable[[], dict],
    t0: float,
) -> BoundResult:
    sol = raw["solution"]
    common = dict(
        s_start=float(win.s[0]),
        s_end=float(win.s[-1]),
        entry_speed=win.entry_speed,
        solve_ms=sol.solve_ms,
        build_ms=raw["build_ms"],
        iterations=sol.iterations,
        intervals=win.n,
    )
    if not sol.success:
        return BoundResult(kind, BoundStatus.FAILED, message=f"ipopt: {sol.status}", **common)
    e = raw["X"][0]
    info = {
        "free_start": win.free_start,
        "patch_start": win.patch_start,
        "duration": _duration(win.ds, s_dot),
        "plan_duration": _duration(win.ds, win.plan_v),
        "ipopt_status": sol.status,
        "total_ms": 1e3 * (time.perf_counter() - t0),
        **extra(),
    }
    return BoundResult(
        kind,
        BoundStatus.SOLVED,
        value=float(np.max(np.abs(e))),
        s=win.s.copy(),
        e=e.copy(),
        speed=speed.copy(),
        plan_speed=win.plan_v.copy(),
        info=info,
        **common,
    )


def clairvoyant_bound(
    problem: Problem, *, plan: VelocityPlan | None = None, options: BoundOptions = DEFAULT_OPTIONS
) -> BoundResult:
    """The least largest distance from the path any controller can keep if it learns the floor at the first patch.

    Parameters
    ----------
    problem
        The scenario: path, robot, loads and the floor with its patches.
    plan
        The nominal plan the controllers follow until they meet a patch; by default
        :func:`planmpc.control.registry.nominal_floor_plan` (the optimal profile on the
        nominal floor, no patches).
    options
        Window, grid, model and solver settings.

    Returns
    -------
    BoundResult
        ``kind="robot"``; ``no_patch`` without a patch on the path, ``failed`` with the
        reason when the program was not solved. ``info`` holds the largest friction use
        and motor ratio of the solution (evaluated by the numpy models) and the motion's
        duration over the window and the plan's.
    """
    from .robot_ocp import check_point, solve_robot

    t0 = time.perf_counter()
    win = _window("robot", problem, plan, options)
    if isinstance(win, BoundResult):
        return win
    raw = solve_robot(problem.robot, problem.limits.a_max, win, options)
    X = raw["X"]
    s_dot = (X[2] * np.cos(X[1]) - X[3] * np.sin(X[1])) / (1.0 - np.concatenate([win.kappa, win.kappa[-1:]]) * X[0])
    return _finish(
        "robot", win, raw, X[2], s_dot, lambda: check_point(problem.robot, win, X, raw["C"], raw["lam"]), t0
    )


def _pointmass_on(problem: Problem, win: Window, options: BoundOptions) -> BoundResult:
    from .pointmass import solve_pointmass

    t0 = time.perf_counter()
    raw = solve_pointmass(problem, win, options)
    X = raw["X"]
    s_dot = X[2] * np.cos(X[1]) / (1.0 - np.concatenate([win.kappa, win.kappa[-1:]]) * X[0])
    return _finish("pointmass", win, raw, X[2], s_dot, lambda: {"capacity": raw["capacity"]}, t0)


def pointmass_bound(
    problem: Problem, *, plan: VelocityPlan | None = None, options: BoundOptions = DEFAULT_OPTIONS
) -> BoundResult:
    """The same bound for a point at the axle midpoint with the robot's cornering capacity.

    Parameters and result as :func:`clairvoyant_bound` (``kind="pointmass"``);
    ``info["capacity"]`` holds the cornering capacity c per distinct friction
    coefficient of the window (mu as text -> c).
    """
    win = _window("pointmass", problem, plan, options)
    if isinstance(win, BoundResult):
        return win
    return _pointmass_on(problem, win, options)
