"""The controllers ``planmpc simulate --controller`` can run, by name.

Each entry builds a complete controller (:class:`~.base.Controller`) from the
problem, the planned trajectory, the control period and the time horizon.
New controllers (the NMPC and the combined supervisor) register here.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Literal

from ..planning.heuristic import plan_heuristic
from ..planning.result import VelocityPlan
from ..planning.trajectory import Trajectory
from ..problem import Problem
from .base import Controller
from .low_level import LowLevelController, LowLevelDesign

ControllerName = Literal["low", "fixed", "nmpc", "combined"]
Builder = Callable[..., Controller]  # (problem, trajectory, period, horizon, **options) -> controller


def _low(problem: Problem, trajectory: Trajectory, period: float, horizon: float, **options: object) -> Controller:
    return LowLevelController(problem.robot, trajectory, period, horizon, LowLevelDesign(), mu=problem.surface.mu, name="low")


def _fixed(problem: Problem, trajectory: Trajectory, period: float, horizon: float, **options: object) -> Controller:
    design = LowLevelDesign(adaptation=None)
    return LowLevelController(problem.robot, trajectory, period, horizon, design, mu=problem.surface.mu, name="fixed")


#: Grid of the optimal planner when the high level replans (intervals).
REPLAN_GRID = 400


def replan_planner(problem: Problem) -> VelocityPlan:
    """The optimal planner as the high level uses it to re-time the rest of a path.

    :data:`REPLAN_GRID` intervals, or four per piece on paths with more pieces
    than that allows (every piece boundary must be a node).
    """
    from ..planning.optimal import plan_optimal
    from ..planning.pieces import build_pieces

    pieces = len(build_pieces(problem))
    return plan_optimal(problem, grid=max(REPLAN_GRID, 4 * pieces))


def nominal_floor_plan(problem: Problem) -> VelocityPlan:
    """The optimal profile on the floor the robot expects: the nominal mu, no patches (it cannot know them)."""
    from ..surface import Surface

    return replan_planner(dataclasses.replace(problem, surface=Surface(problem.surface.mu)))


def _high(friction_aware: bool, name: str) -> Builder:
    def build(problem: Problem, trajectory: Trajectory, period: float, horizon: float, **options: object) -> Controller:
        from .high_level import HighLevelController
        from .nmpc.settings import SolveMode

        mode = SolveMode(options.get("nmpc_mode", SolveMode.RTI))
        return HighLevelController(
            problem, trajectory, period, horizon, friction_aware=friction_aware, planner=replan_planner, mode=mode, name=name
        )

    return build


def default_plan(name: str, problem: Problem) -> VelocityPlan:
    """The reference a controller follows unless told otherwise: the paper's heuristic for the low level,
    the traction-aware optimum on the nominal floor for the high level."""
    if name in ("nmpc", "combined"):
        return nominal_floor_plan(problem)
    return plan_heuristic(problem)


#: name -> (builder, one-line description)
CONTROLLERS: dict[str, tuple[Builder, str]] = {
    "low": (_low, "the paper's low level: self-tuning pole-placement PID per wheel on the heuristic profile, no position feedback"),
    "fixed": (_fixed, "the same wheel-speed loops with PID gains fixed for the nominal robot (for comparison)"),
    "nmpc": (_high(False, "nmpc"), "NMPC path tracking over the adaptive PIDs at the nominal mu, no slip detection"),
    "combined": (_high(True, "combined"), "NMPC + adaptive PIDs + slip detection, friction map and replanning"),
}
CONTROLLER_NAMES: tuple[str, ...] = tuple(CONTROLLERS)


def build_controller(
    name: str, problem: Problem, trajectory: Trajectory, period: float, horizon: float, **options: object
) -> Controller:
    """The controller called ``name``; ``options`` reach its builder (``nmpc_mode`` for the high level).

    Raises
    ------
    ValueError
        For an unknown name.
    """
    try:
        builder = CONTROLLERS[name][0]
    except KeyError:
        raise ValueError(f"unknown controller {name!r}; expected one of {', '.join(CONTROLLER_NAMES)}") from None
    return builder(problem, trajectory, period, horizon, **options)
