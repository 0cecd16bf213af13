"""``planmpc simulate``: one closed-loop run of a problem."""

from __future__ import annotations

import argparse

from ..progress import note
from . import Infeasible, add_json_plot, add_problem, add_seed, csv_target, plot_target, print_json


def _progress(t: float, limit: float) -> None:
    note("simulate", f"t = {t:.0f} s of at most {limit:.0f} s")


def cmd_simulate(args: argparse.Namespace) -> int:
    from ..control.registry import caution_options
    from ..loader import load_problem
    from ..sim.simulator import NoPlan, simulate

    plot = plot_target(args)
    csv = csv_target(args)
    problem = load_problem(args.problem)
    options: dict[str, object] = {"nmpc_mode": args.nmpc_mode}
    if args.caution != "default":
        options |= caution_options(args.controller, args.caution)  # a float or None once parsed
    try:
        result = simulate(problem, args.controller, seed=args.seed, progress=_progress, controller_options=options)
    except NoPlan as exc:
        raise Infeasible(f"{problem.name}: no trajectory to follow: {exc}") from None
    if csv is not None:
        result.log.to_csv(csv)
    if plot is not None:
        from ..report.sim_figure import plot_simulation

        plot_simulation(problem, result, plot)
    if args.json:
        print_json(result.as_dict())
    else:
        from ..report.summary import format_simulation

        print(format_simulation(result))
    return 0


def parse_caution(text: str) -> float | None | str:
    """``--caution``: a fraction in (0, 1], ``none``, or ``default`` (the controller's own)."""
    from ..control.registry import checked_caution

    word = text.strip().lower()
    if word in ("none", "default"):
        return None if word == "none" else "default"
    try:
        return checked_caution(float(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a fraction in (0, 1] of the nominal mu, or none, got {text!r}") from None


def register(sub: argparse._SubParsersAction) -> None:
    from ..control.registry import CONTROLLERS

    described = "; ".join(f"{name}: {desc}" for name, (_, desc) in CONTROLLERS.items())
    p = sub.add_parser("simulate", help="closed-loop simulation of the robot on a problem's path")
    add_problem(p)
    p.add_argument(
        "--controller", default="combined", choices=tuple(CONTROLLERS),
        help=f"the controller (default combined). {described}",
    )
    add_seed(p)
    p.add_argument(
        "--caution", type=parse_caution, default="default", metavar="F",
        help="combined, perfect-detection: until the floor has shown a patch, plan the curves at the speed F times "
        "the nominal mu carries (default: 0.3; none: full speed until a patch is met, as combined-fast); "
        "ignored by the other controllers",
    )
    p.add_argument(
        "--nmpc-mode",
        choices=("rti", "converged", "opti"),
        default="rti",
        help="how the NMPC (nmpc, combined) solves each step: real-time iteration, one QP per step with HPIPM (default), "
        "ipopt to convergence, or the same OCP through casadi.Opti (the baseline)",
    )
    p.add_argument("--csv", metavar="FILE", help="write the time series (one row per control period)")
    add_json_plot(p)
    p.set_defaults(func=cmd_simulate)
