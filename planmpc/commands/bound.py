"""``planmpc bound``: the clairvoyant error bounds of a problem (robot model and point mass).

Exit status: 0 when the robot bound is solved or there is no patch (value
null); 3 when its solve failed, with ipopt's reason on standard error (with
``--json`` the object, holding both bounds' statuses, is printed first).
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from . import Infeasible, add_json_plot, add_problem, plot_target, print_json


def _progress(text: str) -> None:
    print(f"[bound] {text}", file=sys.stderr, flush=True)


def _positive(key: str, text: str) -> float:
    from ..errors import InputError

    try:
        value = float(text)
    except ValueError:
        raise InputError(f"expected a positive number, got {text!r}", key=key) from None
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"expected a positive number, got {text!r}", key=key)
    return value


def format_bounds(summary: dict[str, Any]) -> str:
    """The text report of :func:`cmd_bound`'s summary."""
    robot, pm = summary["robot"], summary["pointmass"]
    head = f"{summary['problem']}: clairvoyant error bounds"
    if robot["s_start"] is not None:
        head += (
            f" over s {robot['s_start']:.3f}-{robot['s_end']:.3f} m, entry speed {robot['entry_speed']:.3f} m/s, "
            f"{robot['intervals']} intervals (sideslip {summary['options']['sideslip']}, windows {summary['options']['windows']})"
        )
    lines = [head]
    for name, r in (("robot bound", robot), ("point-mass bound", pm)):
        if r["status"] == "no_patch":
            lines.append(f"  {name}: none ({r['message']})")
        elif r["status"] != "solved":
            lines.append(f"  {name}: failed ({r['message']})")
        else:
            lines.append(
                f"  {name}: {r['value']:.4f} m  (ipopt {r['iterations']} iterations, solve {r['solve_ms']:.0f} ms"
                + (f", build {r['build_ms']:.0f} ms" if r["build_ms"] else "")
                + ")"
            )
    cap = pm.get("info", {}).get("capacity")
    if cap:
        lines.append("  cornering capacity c: " + ", ".join(f"{c:.3f} at mu {mu}" for mu, c in cap.items()))
    return "\n".join(lines)


def cmd_bound(args: argparse.Namespace) -> int:
    from ..clairvoyant import SIDESLIP_MODELS, WINDOW_MODES, BoundOptions, clairvoyant_bound, pointmass_bound
    from ..control.registry import nominal_floor_plan
    from ..errors import InputError
    from ..loader import load_problem

    if args.sideslip not in SIDESLIP_MODELS:
        raise InputError(f"expected one of {', '.join(SIDESLIP_MODELS)}, got {args.sideslip!r}", key="--sideslip")
    if args.windows not in WINDOW_MODES:
        raise InputError(f"expected one of {', '.join(WINDOW_MODES)}, got {args.windows!r}", key="--windows")
    ds = _positive("--ds", args.ds)
    after = _positive("--after", args.after)
    plot = plot_target(args)
    problem = load_problem(args.problem)
    options = BoundOptions(ds=ds, after=after, sideslip=args.sideslip, windows=args.windows)
    plan = None
    if problem.surface.patches:
        _progress("planning the nominal floor")
        plan = nominal_floor_plan(problem)
    _progress("point-mass bound")
    pm = pointmass_bound(problem, plan=plan, options=options)
    _progress("robot bound")
    robot = clairvoyant_bound(problem, plan=plan, options=options)
    summary = {
        "problem": problem.name,
        "robot": robot.as_dict(),
        "pointmass": pm.as_dict(),
        "options": {"ds": ds, "after": after, "sideslip": args.sideslip, "windows": args.windows},
    }
    if plot is not None:
        from ..report.bound_figure import plot_bounds

        plot_bounds(problem, robot, pm, plan.trajectory if plan is not None else None, plot)
    if args.json:
        print_json(summary)
    else:
        print(format_bounds(summary))
    if robot.status.value == "failed":
        raise Infeasible(f"{problem.name}: robot bound: {robot.message}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "bound",
        help="clairvoyant error bounds: the least largest distance from the path any controller can keep "
        "if it learns the floor at the first patch (robot model and point mass)",
    )
    add_problem(p)
    p.add_argument("--sideslip", default="free", metavar="MODEL", help="robot sideslip model: free (default), tyre or none")
    p.add_argument("--windows", default="first", metavar="MODE", help="first (default): one window from the first patch; each: one per group of patches")
    p.add_argument("--ds", default="0.05", metavar="M", help="grid interval (m, default 0.05)")
    p.add_argument("--after", default="4.0", metavar="M", help="window length past the last patch (m, default 4)")
    add_json_plot(p)
    p.set_defaults(func=cmd_bound)
