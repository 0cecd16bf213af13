"""``planmpc plan``: path + velocity profile."""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING

from ..errors import InputError
from . import Infeasible, add_json_plot, add_problem, csv_target, plot_target, print_json, warn

if TYPE_CHECKING:  # types only: a plain `plan` imports as little as it can
    from ..planning.grid import OptimalSolver
    from ..planning.result import VelocityPlan
    from ..problem import Problem

#: Profiles ``plan --profile`` offers.
PROFILES = ("heuristic", "ruckig", "optimal")
#: Largest finite ``--jerk`` (m/s^3): the range of ``[limits] j_max``; ``inf`` means no jerk limit.
MAX_JERK = 1e5
#: ``--dt`` range (s) and the most rows a ``plan --csv`` writes.
DT_RANGE = (1e-4, 60.0)
MAX_CSV_ROWS = 10_000_000


def parse_jerk(text: str) -> float:
    """``--jerk``: a positive number up to :data:`MAX_JERK`, or ``inf``."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number up to {MAX_JERK:g}, or inf, got {text!r}") from None
    if not (0 < value <= MAX_JERK or value == math.inf):
        raise argparse.ArgumentTypeError(f"expected a positive number up to {MAX_JERK:g}, or inf (no jerk limit), got {text!r}")
    return value


def parse_dt(text: str) -> float:
    """``--dt``: a sample period from 1e-4 to 60 s."""
    lo, hi = DT_RANGE
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds from {lo:g} to {hi:g}, got {text!r}") from None
    if not lo <= value <= hi:
        raise argparse.ArgumentTypeError(f"expected a number of seconds from {lo:g} to {hi:g}, got {text!r}")
    return value


def parse_grid(text: str) -> int:
    """``--grid``: a positive whole number of grid intervals (at most a million)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number from 1 to 1000000, got {text!r}") from None
    if not 1 <= value <= 1_000_000:
        raise argparse.ArgumentTypeError(f"expected a whole number from 1 to 1000000, got {text!r}")
    return value


def add_optimal_options(p: argparse.ArgumentParser, default_solver: bool = False) -> None:
    """``--grid N`` and ``--solver fast|exact`` of the optimal profile."""
    from ..planning.grid import DEFAULT_GRID, INTERVALS_PER_PIECE, OPTIMAL_SOLVERS

    p.add_argument(
        "--grid", type=parse_grid, metavar="N", default=None,
        help=f"grid intervals of the optimal profile (default {DEFAULT_GRID}, or {INTERVALS_PER_PIECE} per piece "
        "on paths with more pieces)",
    )
    p.add_argument(
        "--solver", choices=OPTIMAL_SOLVERS, default="fast" if default_solver else None,
        help="optimal profile solver: fast reachability passes or exact ipopt (default fast)",
    )


def plan_optimal_checked(problem: Problem, grid: int | None, solver: OptimalSolver | None) -> VelocityPlan:
    """:func:`~planmpc.planning.optimal.plan_optimal`; a ``--grid`` too small for the path is bad input."""
    from ..planning.grid import GridTooSmall
    from ..planning.optimal import plan_optimal

    try:
        return plan_optimal(problem, grid, solver or "fast")
    except GridTooSmall as exc:
        raise grid_error(problem, exc) from None


def grid_error(problem: object, exc: Exception) -> InputError:
    """The bad-input error of a ``--grid`` smaller than the problem's number of pieces."""
    return InputError(f"{exc}: give a larger --grid or leave it out", file=getattr(problem, "source", None), key="--grid")


def make_plan(problem: Problem, args: argparse.Namespace) -> VelocityPlan:
    """The plan the options ask for."""
    from ..planning import plan_heuristic

    if args.profile != "optimal":
        for option in ("grid", "solver"):
            if getattr(args, option) is not None:
                raise InputError(f"--{option} applies to --profile optimal only", key=f"--{option}")
    if args.profile == "optimal":
        if args.jerk is not None:
            raise InputError("--jerk applies to --profile ruckig only", key="--jerk")
        return plan_optimal_checked(problem, args.grid, args.solver)
    if args.profile == "heuristic":
        if args.jerk is not None:
            raise InputError("--jerk applies to --profile ruckig only", key="--jerk")
        return plan_heuristic(problem)
    from ..planning.ruckig_profile import plan_ruckig

    return plan_ruckig(problem, args.jerk)


def cmd_plan(args: argparse.Namespace) -> int:
    from ..loader import load_problem
    from ..report.summary import format_plan_summary, plan_summary

    plot = plot_target(args)
    csv = csv_target(args)
    if args.dt is not None and csv is None:
        raise InputError("--dt is the sample period of --csv: give --csv FILE too", key="--dt")
    problem = load_problem(args.problem)
    plan = make_plan(problem, args)
    if not plan.ok:
        raise Infeasible(f"{problem.name}: {plan.message}")
    trajectory = plan.trajectory
    assert trajectory is not None  # a plan that is ok has one
    dt = 0.01 if args.dt is None else args.dt
    if csv is not None:
        rows = trajectory.duration / dt + 2
        if rows > MAX_CSV_ROWS:
            raise InputError(
                f"the CSV would have {rows:.3g} rows (more than {MAX_CSV_ROWS:g}) for a {trajectory.duration:.6g} s "
                f"profile: give --dt {trajectory.duration / (MAX_CSV_ROWS - 2):.2g} or more",
                key="--dt",
            )
    from ..planning.violations import check_profile
    from ..report.summary import friction_warning

    check = check_profile(problem, trajectory)
    summary = plan_summary(problem, plan, check)
    if csv is not None:
        trajectory.to_csv(csv, dt=dt)
    if plot is not None:
        from ..report.plan_figure import plot_plan

        plot_plan(problem, plan, plot, check=check)
    if args.json:
        print_json(summary)
    else:
        print(format_plan_summary(summary))
    warning = friction_warning(summary["friction_use_max"], summary["friction_use_max_at_s"], f"the {args.profile} profile")
    if warning:
        warn(warning)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="path and velocity profile")
    add_problem(p)
    p.add_argument("--profile", choices=PROFILES, default="heuristic", help="which planner (default: heuristic)")
    p.add_argument(
        "--jerk", type=parse_jerk, metavar="J",
        help=f"jerk limit for --profile ruckig (m/s^3, up to {MAX_JERK:g}, or inf; default [limits] j_max)",
    )
    p.add_argument("--csv", metavar="FILE", help="write the trajectory sampled every --dt seconds")
    p.add_argument(
        "--dt", type=parse_dt, default=None, metavar="DT",
        help=f"CSV sample period (s, {DT_RANGE[0]:g} to {DT_RANGE[1]:g}; default 0.01)",
    )
    add_optimal_options(p)
    add_json_plot(p)
    p.set_defaults(func=cmd_plan)
