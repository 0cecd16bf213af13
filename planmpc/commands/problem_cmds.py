"""``planmpc problems``, ``planmpc check`` and ``planmpc body``."""

from __future__ import annotations

import argparse
from typing import Any

from . import add_json_plot, add_problem, plot_target, print_json, warn


def cmd_problems(args: argparse.Namespace) -> int:
    from ..loader import bundled_problems, load_problem

    rows: list[dict[str, Any]] = []
    for name in bundled_problems():
        problem = load_problem(name)
        rows.append({"name": name, "description": problem.description, "length": problem.path.length})
    if args.json:
        print_json({"problems": rows})
    else:
        width = max(len(r["name"]) for r in rows)
        for r in rows:
            print(f"{r['name']:<{width}}  {r['description']}")
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    from ..loader import load_problem
    from ..planning import plan_heuristic
    from ..planning.violations import check_profile
    from ..report.summary import format_problem_summary, friction_warning, problem_summary

    plot = plot_target(args)
    problem = load_problem(args.problem)
    heuristic = plan_heuristic(problem)
    check = check_profile(problem, heuristic.trajectory) if heuristic.trajectory is not None else None
    summary = problem_summary(problem, check)
    if plot is not None:
        from ..report.path_figure import plot_problem

        plot_problem(problem, plot)
    if args.json:
        print_json(summary)
    else:
        print(format_problem_summary(summary))
        print(f"ok: {problem.source}")
    warning = friction_warning(
        summary["heuristic_friction_use_max"], summary["heuristic_friction_use_max_at_s"], "the heuristic profile"
    )
    if warning:
        warn(warning)
    return 0


def cmd_body(args: argparse.Namespace) -> int:
    from ..body import load_body
    from ..loader import parse_problem, read_toml, resolve_problem
    from ..report.summary import body_summary, format_mass_properties, robot_body_summary

    plot = plot_target(args)
    file = resolve_problem(args.file)
    data = read_toml(file)
    if "body" in data:
        body = load_body(file)
        summary = body_summary(body)
        if plot is not None:
            from ..report.body_figure import plot_body

            plot_body(body, plot)
    else:
        problem = parse_problem(data, file)
        summary = robot_body_summary(problem)
        if plot is not None:
            from ..report.body_figure import plot_robot

            plot_robot(problem, plot)
    if args.json:
        print_json(summary)
    else:
        print(format_mass_properties(summary))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("problems", help="list the bundled problems")
    p.add_argument("--json", action="store_true", help="print a JSON object")
    p.set_defaults(func=cmd_problems)

    p = sub.add_parser("check", help="validate a problem and summarise it")
    add_problem(p)
    add_json_plot(p)
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("body", help="mass, CoG and inertia of a body file or of a problem's robot")
    p.add_argument("file", metavar="FILE", help="a body file, a problem file or a bundled problem's name")
    add_json_plot(p)
    p.set_defaults(func=cmd_body)
