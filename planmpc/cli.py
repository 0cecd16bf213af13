"""The ``planmpc`` command line: parse, call one public function, print.

Exit status (../shared/spec/cli.md): 0 done; 2 bad input (one line on stderr
naming file, key, expected vs got); 3 a well-formed problem that cannot be
solved; 1 an internal failure (traceback only with ``--debug``).

The subcommands live in :mod:`planmpc.commands`, one module each. Heavy
libraries (casadi, matplotlib) are imported inside the commands that need
them, so that quick commands start quickly.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import traceback
from typing import Callable, Sequence

from .commands import Infeasible
from .errors import InputError

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT, EXIT_INFEASIBLE = 0, 1, 2, 3

#: Command modules of :mod:`planmpc.commands`, in the order ``--help`` lists them.
COMMAND_MODULES = (
    "problem_cmds",
    "plan",
    "compare",
    "simulate",
    "bound",
    "experiment",
    "bench",
)

#: The main job, run by a bare ``planmpc``.
DEFAULT_COMMAND = ("demo",)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``planmpc`` command."""
    parser = argparse.ArgumentParser(
        prog="planmpc",
        description="Motion planning and model predictive control of differential-drive mobile robots.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks of internal failures")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(f"planmpc.commands.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``planmpc`` command; returns the exit status."""
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    if args.command is None:
        args = parser.parse_args([*argv, *DEFAULT_COMMAND])
    func: Callable[[argparse.Namespace], int] = args.func
    try:
        return func(args)
    except InputError as exc:
        print(f"planmpc: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except Infeasible as exc:
        print(f"planmpc: infeasible: {exc}", file=sys.stderr)
        return EXIT_INFEASIBLE
    except KeyboardInterrupt:
        print("planmpc: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except Exception as exc:  # noqa: BLE001 - the CLI's last line of defence
        if args.debug:
            traceback.print_exc()
        else:
            print(f"planmpc: internal error: {type(exc).__name__}: {exc} (run with --debug for the traceback)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    raise SystemExit(main())
