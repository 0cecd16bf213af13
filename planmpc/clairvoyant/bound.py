"""The public entry points: :func:`clairvoyant_bound` (robot model) and :func:`pointmass_bound`."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable

import numpy as np

from ..planning.result import VelocityPlan
from ..problem import Problem
from .result import BoundResult, BoundStatus
from .window import BoundOptions, EntryState, Window, WindowError, build_window, patch_groups, patch_span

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


def _times(ds: np.ndarray, s_dot: np.ndarray) -> np.ndarray:
    """Time (s) of the nodes with the progress speed ds/dt there (trapezoid in 1 / s_dot), shape (N + 1,)."""
    inv = 1.0 / np.maximum(s_dot, 1e-9)
    return np.concatenate([[0.0], np.cumsum(0.5 * ds * (inv[:-1] + inv[1:]))])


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
    t = _times(win.ds, s_dot)
    info = {
        "free_start": win.free_start,
        "patch_start": win.patch_start,
        "duration": float(t[-1]),
        "plan_duration": float(_times(win.ds, win.plan_v)[-1]),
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
        t=t,
        info=info,
        **common,
    )


def _each_window(
    problem: Problem,
    plan: VelocityPlan | None,
    options: BoundOptions,
    one: Callable[..., BoundResult],
    entry: EntryState | None,
) -> BoundResult:
    """``one`` on every group of patches alone (``options.windows == "each"``); the largest bound."""
    from ..surface import Surface

    groups = patch_groups(problem, options.after)
    if len(groups) <= 1:
        return one(problem, plan=plan, options=dataclasses.replace(options, windows="first"), entry=entry)
    plan = plan if plan is not None else _nominal_plan(problem)
    single = dataclasses.replace(options, windows="first")
    results = [
        one(
            dataclasses.replace(problem, surface=Surface(problem.surface.mu, group)),
            plan=plan,
            options=single,
            entry=entry if i == 0 else None,
        )
        for i, group in enumerate(groups)
    ]
    windows = [
        {"s_start": r.s_start, "s_end": r.s_end, "status": r.status.value, "value": r.value, "message": r.message}
        for r in results
    ]
    failed = [r for r in results if not r.solved]
    if failed:
        worst = failed[0]
        message = "; ".join(f"window {r.s_start:.4g}-{r.s_end:.4g} m: {r.message}" for r in failed)
    else:
        worst = max(results, key=lambda r: r.value or 0.0)
        message = ""
    return dataclasses.replace(
        worst,
        message=message,
        solve_ms=sum(r.solve_ms for r in results),
        build_ms=sum(r.build_ms for r in results),
        iterations=sum(r.iterations for r in results),
        info={**worst.info, "windows": windows},
    )


def clairvoyant_bound(
    problem: Problem,
    *,
    plan: VelocityPlan | None = None,
    options: BoundOptions = DEFAULT_OPTIONS,
    entry: EntryState | None = None,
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
    entry
        The robot's state at the first patch's start, if not the plan's (e.g. a run's, to bound
        what that run could still have done); with ``windows="each"`` it applies to the first window.

    Returns
    -------
    BoundResult
        ``kind="robot"``; ``no_patch`` without a patch on the path, ``failed`` with the
        reason when the program was not solved. ``info`` holds the largest friction use
        and motor ratio of the solution (evaluated by the numpy models) and the motion's
        duration over the window and the plan's.
    """
    from .robot_ocp import check_point, solve_robot

    if options.windows == "each":
        return _each_window(problem, plan, options, clairvoyant_bound, entry)
    t0 = time.perf_counter()
    win = _window("robot", problem, plan, options)
    if isinstance(win, BoundResult):
        return win
    if entry is not None:
        win = dataclasses.replace(win, entry_speed=entry.speed)
    raw = solve_robot(problem.robot, problem.limits, win, options, entry=entry)
    X = raw["X"]
    s_dot = (X[2] * np.cos(X[1]) - X[3] * np.sin(X[1])) / (1.0 - np.concatenate([win.kappa, win.kappa[-1:]]) * X[0])
    return _finish(
        "robot", win, raw, X[2], s_dot, lambda: check_point(problem.robot, win, X, raw["C"], raw["lam"]), t0
    )


def _pointmass_on(problem: Problem, win: Window, options: BoundOptions, entry: EntryState | None) -> BoundResult:
    from .pointmass import solve_pointmass

    t0 = time.perf_counter()
    raw = solve_pointmass(problem, win, options, entry)
    X = raw["X"]
    s_dot = X[2] * np.cos(X[1]) / (1.0 - np.concatenate([win.kappa, win.kappa[-1:]]) * X[0])
    return _finish("pointmass", win, raw, X[2], s_dot, lambda: {"capacity": raw["capacity"]}, t0)


def pointmass_bound(
    problem: Problem,
    *,
    plan: VelocityPlan | None = None,
    options: BoundOptions = DEFAULT_OPTIONS,
    entry: EntryState | None = None,
) -> BoundResult:
    """The same bound for a point at the axle midpoint with the robot's cornering capacity.

    Parameters and result as :func:`clairvoyant_bound` (``kind="pointmass"``);
    ``info["capacity"]`` holds the cornering capacity c per distinct friction
    coefficient of the window (mu as text -> c).
    """
    if options.windows == "each":
        return _each_window(problem, plan, options, pointmass_bound, entry)
    win = _window("pointmass", problem, plan, options)
    if isinstance(win, BoundResult):
        return win
    if entry is not None:
        win = dataclasses.replace(win, entry_speed=entry.speed)
    return _pointmass_on(problem, win, options, entry)
