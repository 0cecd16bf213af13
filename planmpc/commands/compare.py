"""``planmpc compare``: the heuristic, ruckig and optimal profiles side by side."""

from __future__ import annotations

import argparse

from . import Infeasible, add_json_plot, add_problem, plot_target, print_json
from .plan import MAX_JERK, add_optimal_options, grid_error, parse_jerk


def cmd_compare(args: argparse.Namespace) -> int:
    from ..loader import load_problem
    from ..planning.comparison import compare_profiles
    from ..planning.grid import GridTooSmall
    from ..report.compare_table import compare_summary, format_compare_table

    plot = plot_target(args)
    problem = load_problem(args.problem)
    try:
        cmp = compare_profiles(problem, grid=args.grid, solver=args.solver, jerk=args.jerk)
    except GridTooSmall as exc:
        raise grid_error(problem, exc) from None
    if cmp.failures:
        raise Infeasible(f"{problem.name}: " + "; ".join(cmp.failures))
    summary = compare_summary(cmp)
    if plot is not None:
        from ..report.compare_figure import plot_comparison

        plot_comparison(cmp, plot)
    if args.json:
        print_json(summary)
    else:
        print(format_compare_table(summary))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compare", help="heuristic, ruckig and optimal profiles side by side, checked against every limit")
    add_problem(p)
    p.add_argument(
        "--jerk", type=parse_jerk, metavar="J",
        help=f"jerk limit of the ruckig profile (m/s^3, up to {MAX_JERK:g}, or inf; default [limits] j_max)",
    )
    add_optimal_options(p, default_solver=True)
    add_json_plot(p)
    p.set_defaults(func=cmd_compare)
