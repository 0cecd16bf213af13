"""The heuristic, ruckig (jerk-limited) and optimal profiles of one problem, checked by the one checker."""

from __future__ import annotations

from dataclasses import dataclass

from ..problem import Problem
from .constraints import Constraint, build_constraints
from .heuristic import plan_heuristic
from .optimal import OptimalSolver, plan_optimal
from .pieces import build_pieces
from .result import ProfileKind, VelocityPlan
from .ruckig_profile import plan_ruckig
from .violations import ProfileCheck, check_profile

#: The methods of a comparison, in order.
METHODS: tuple[ProfileKind, ...] = ("heuristic", "ruckig", "optimal")


@dataclass(frozen=True)
class MethodResult:
    """One method's plan and, when it found one, the checker's verdict on it."""

    plan: VelocityPlan
    check: ProfileCheck | None


@dataclass(frozen=True)
class Comparison:
    """The three methods on one problem.

    Attributes
    ----------
    problem : the problem
    methods : method name -> its result, in :data:`METHODS` order
    constraints : the limits every profile was checked against
    """

    problem: Problem
    methods: dict[str, MethodResult]
    constraints: tuple[Constraint, ...]

    @property
    def failures(self) -> list[str]:
        """"method: reason" for every method that found no profile."""
        return [f"{name}: {r.plan.message}" for name, r in self.methods.items() if not r.plan.ok]


def compare_profiles(
    problem: Problem, grid: int | None = None, solver: OptimalSolver = "fast", jerk: float | None = None
) -> Comparison:
    """Plan ``problem`` with the heuristic, ruckig (``jerk``, default ``limits.j_max``) and the optimum.

    ``grid`` is the optimal profile's number of intervals (None: its default,
    :func:`~planmpc.planning.optimal.auto_grid`).

    Every profile found is checked on a dense sampling by
    :func:`~planmpc.planning.violations.check_profile` against the same limits.
    """
    plans = {
        "heuristic": plan_heuristic(problem),
        "ruckig": plan_ruckig(problem, jerk),
        "optimal": plan_optimal(problem, grid, solver),
    }
    constraints = build_constraints(problem, build_pieces(problem))
    methods = {
        name: MethodResult(plan, check_profile(problem, plan.trajectory, constraints) if plan.trajectory is not None else None)
        for name, plan in plans.items()
    }
    return Comparison(problem, methods, constraints)
