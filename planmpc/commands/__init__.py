"""The ``planmpc`` subcommands, one module each.

Each module defines ``register(sub)``, which adds its subparser(s) to the
argparse sub-parsers object and sets ``func`` to a function of the parsed
arguments returning the exit status. A command parses, calls one public
function of the library and prints; it holds no logic of its own. A new
command is also named in :data:`planmpc.cli.COMMANDS` (the module a run of
that command imports).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


class Infeasible(Exception):
    """Raised by a command whose well-formed problem has no solution (exit status 3)."""


def warn(message: str) -> None:
    """One line ``planmpc: warning: ...`` on stderr (results stay on stdout)."""
    print(f"planmpc: warning: {message}", file=sys.stderr)


def print_json(obj: Any) -> None:
    """Write one JSON object on stdout (NaN and inf are refused: they are not JSON)."""
    json.dump(obj, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def plot_target(args: argparse.Namespace) -> Path | None:
    """The ``--plot`` file, checked (writable, a known format by its suffix) before any work, or None."""
    from ..files import check_figure_file

    return check_figure_file(args.plot) if getattr(args, "plot", None) else None


def csv_target(args: argparse.Namespace) -> Path | None:
    """The ``--csv`` file, checked writable before any work, or None."""
    from ..files import check_writable

    return check_writable(args.csv, key="--csv") if getattr(args, "csv", None) else None


#: Largest ``--seed`` (numpy's seeds are 32-bit words; larger ones would be folded).
MAX_SEED = 2**32 - 1


def parse_seed(text: str) -> int:
    """``--seed``: a whole number from 0 to 2^32 - 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number from 0 to {MAX_SEED}, got {text!r}") from None
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"expected a whole number from 0 to {MAX_SEED}, got {text!r}")
    return value


def add_seed(p: argparse.ArgumentParser) -> None:
    """The ``--seed N`` option of the commands that simulate."""
    p.add_argument("--seed", type=parse_seed, default=0, metavar="N", help=f"seed of the sensor noise, 0 to {MAX_SEED} (default 0)")


def add_json_plot(p: argparse.ArgumentParser, *, plot: bool = True) -> None:
    """The common ``--json`` and ``--plot FILE`` options."""
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout and nothing else there")
    if plot:
        p.add_argument("--plot", metavar="FILE", help="write the figure (PNG, PDF, SVG: by the suffix)")


def add_problem(p: argparse.ArgumentParser) -> None:
    """The positional PROBLEM argument."""
    p.add_argument("problem", metavar="PROBLEM", help="a problem file or a bundled problem's name")
