"""``planmpc experiment`` and ``planmpc demo``: low vs nmpc vs combined, figures, metrics, report."""

from __future__ import annotations

import argparse

from ..progress import note
from . import Infeasible, add_problem, add_seed, print_json

#: The main job's problem and output directory.
DEMO_PROBLEM, DEMO_OUT = "paper-course", "planmpc-out"


def _progress(message: str) -> None:
    note("experiment", message)


def run(problem_name: str, out: str, seed: int, as_json: bool) -> int:
    """Run the experiment on one problem and write everything into ``out``."""
    from ..experiment import experiment_metrics, metrics_table, run_experiment
    from ..files import check_output_dir
    from ..loader import load_problem
    from ..report.experiment_report import EXPERIMENT_FILES
    from ..sim.simulator import NoPlan

    out_dir = check_output_dir(out, EXPERIMENT_FILES)
    problem = load_problem(problem_name)
    try:
        result = run_experiment(problem, seed=seed, progress=_progress)
    except NoPlan as exc:
        raise Infeasible(f"{problem.name}: no trajectory to follow: {exc}") from None
    from ..report.experiment_report import write_experiment

    _progress("writing figures and the report")
    files = write_experiment(result, out_dir)
    if as_json:
        print_json({**experiment_metrics(result), "files": [str(f) for f in files]})
    else:
        print(metrics_table(result))
        print()
        print(f"wrote {len(files)} files to {out_dir}/: " + ", ".join(f.name for f in files))
    return 0


def cmd_experiment(args: argparse.Namespace) -> int:
    return run(args.problem, args.out, args.seed, args.json)


def cmd_demo(args: argparse.Namespace) -> int:
    return run(DEMO_PROBLEM, args.out, args.seed, args.json)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("experiment", help="the paper's experiment: low vs nmpc vs combined on one problem, figures and report")
    add_problem(p)
    p.add_argument("--out", default="planmpc-out", metavar="DIR", help="output directory (default ./planmpc-out)")
    add_seed(p)
    p.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    p.set_defaults(func=cmd_experiment)

    p = sub.add_parser("demo", help=f"the main job: the experiment on {DEMO_PROBLEM} into ./{DEMO_OUT}")
    p.add_argument("--out", default=DEMO_OUT, metavar="DIR", help=f"output directory (default ./{DEMO_OUT})")
    add_seed(p)
    p.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    p.set_defaults(func=cmd_demo)
