"""planmpc: optimisation-based motion planning and model predictive control of wheeled mobile robots.

The documented Python API (everything in ``planmpc.__all__``; options are
keyword-only; SI units):

- problems: :func:`load_problem` (a file or a bundled problem's name),
  :func:`problem_from_dict` (the same tables built in Python),
  :func:`bundled_problems`; the types :class:`Problem`, :class:`Limits`,
  :class:`PathSpec`; malformed input raises :class:`InputError`;
- planning: :func:`plan` (heuristic, ruckig or optimal profile),
  :func:`compare` (all three, checked), :func:`check` (any trajectory against
  every limit);
- control: :class:`RobotController` runs planmpc's low level or NMPC in your
  own loop on your own plant (:class:`Reading` in, :class:`Command` out);
  :func:`simulate` runs them on planmpc's plant; :func:`run_experiment` and
  :func:`write_experiment` are ``planmpc experiment``.

The examples in ``examples/`` use exactly these; ``python -m planmpc --help``
is the command line (docs/cli.md).
"""

from .api import (
    Command,
    Reading,
    RobotController,
    check,
    compare,
    plan,
    problem_from_dict,
    run_experiment,
    simulate,
    write_experiment,
)
from .errors import InputError
from .loader import bundled_problems, load_problem
from .problem import Limits, PathSpec, Problem

__all__ = [
    "Command",
    "InputError",
    "Limits",
    "PathSpec",
    "Problem",
    "Reading",
    "RobotController",
    "bundled_problems",
    "check",
    "compare",
    "load_problem",
    "plan",
    "problem_from_dict",
    "run_experiment",
    "simulate",
    "write_experiment",
]
__version__ = "0.1.0"
