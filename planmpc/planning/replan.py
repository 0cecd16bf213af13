"""Replanning the rest of a path from where the robot is, at what it has learned of the floor.

:func:`tail_problem` cuts a problem at arc length s (geometry, section caps,
surface patches and loads move with it) and starts it at the robot's speed;
:func:`replan` plans it and expresses the result on the full path again, so a
controller keeps one arc-length coordinate throughout.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..body import Load
from ..geometry import ArcSpec, Line, LineSpec, SectionSpec
from ..problem import PathSpec, Problem
from ..surface import Patch, Surface
from .result import VelocityPlan
from .trajectory import Trajectory

Planner = Callable[[Problem], VelocityPlan]

#: Resolution (m/s) of the start speed when the robot is too fast for the new plan.
START_TOLERANCE = 0.05


def tail_problem(problem: Problem, s: float, v_start: float, surface: Surface | None = None) -> tuple[Problem, float]:
    """The problem from arc length ``s`` on, starting at ``v_start`` (m/s); and the tail's arc-length offset (m).

    ``surface`` replaces the problem's floor (e.g. a learned friction map);
    patches and loads are shifted to the tail's arc length and cut to it.
    """
    tail = problem.path.tail(s)
    off = tail.s_offset
    caps = problem.section_v_max[tail.section_offset :]
    specs: list[SectionSpec] = []
    for sec, cap in zip(tail.path.sections, caps):
        if isinstance(sec, Line):
            specs.append(LineSpec(length=sec.length, v_max=cap))
        else:
            specs.append(ArcSpec(radius=sec.radius, turn=sec.turn, v_max=cap))
    start = tail.path.start
    spec = PathSpec((start.x, start.y), start.heading, max(0.0, v_start), problem.v_end, tuple(specs))
    floor = surface if surface is not None else problem.surface
    length = tail.path.length
    patches = tuple(
        Patch(max(0.0, p.s_start - off), min(length, p.s_end - off), p.mu)
        for p in floor.patches
        if p.s_end - off > 0.0 and p.s_start - off < length
    )
    loads = tuple(
        Load(ld.mass, ld.position, max(0.0, ld.at_s - off), None if ld.until_s is None else ld.until_s - off)
        for ld in problem.loads
        if ld.until_s is None or ld.until_s - off > 0.0
    )
    sub = Problem(
        name=problem.name,
        description=problem.description,
        path_spec=spec,
        path=tail.path,
        robot=problem.robot,
        limits=problem.limits,
        surface=Surface(floor.mu, patches),
        loads=loads,
        source=problem.source,
    )
    return sub, off


def on_full_path(trajectory: Trajectory, problem: Problem, s_offset: float) -> Trajectory:
    """A trajectory planned on a tail, re-expressed on the full path of ``problem``."""
    return Trajectory(
        problem.path,
        trajectory.track,
        trajectory.wheel_radius,
        trajectory.t0,
        trajectory.duration_k,
        np.asarray(trajectory.s0) + s_offset,
        trajectory.v0,
        trajectory.a0,
        trajectory.jerk,
    )


def replan(problem: Problem, s: float, v: float, planner: Planner, surface: Surface | None = None) -> Trajectory | None:
    """Plan the rest of the path from (s, v) on ``surface``; None if no start speed gives a plan.

    When the robot is too fast for the new plan (e.g. friction dropped), the
    plan starts at the highest speed below v that has one (bisection to
    :data:`START_TOLERANCE`); the NMPC then slows down to it.
    """
    if s >= problem.path.length - 1e-6:
        return None  # nothing left to plan: the caller stops

    def attempt(v_start: float) -> Trajectory | None:
        sub, off = tail_problem(problem, s, v_start, surface)
        plan = planner(sub)
        return on_full_path(plan.trajectory, problem, off) if plan.ok and plan.trajectory is not None else None

    best = attempt(v)
    if best is not None:
        return best
    lo, hi = 0.0, v
    best = attempt(0.0)
    if best is None:
        return None
    while hi - lo > START_TOLERANCE:
        mid = 0.5 * (lo + hi)
        found = attempt(mid)
        if found is None:
            hi = mid
        else:
            lo, best = mid, found
    return best
