"""The ``planmpc`` command line: parse, call one public function, print.

Exit status (docs/cli.md): 0 done; 2 bad input (one line on stderr naming
file, key, expected vs got); 3 a well-formed problem that cannot be solved;
4 ``bench --compare``: a benchmark ratio regressed; 1 an internal failure
(traceback only with ``--debug``).

The subcommands live in :mod:`planmpc.commands`, one module each. Heavy
libraries (casadi, matplotlib) are imported inside the commands that need
them, so that quick commands start quickly.

Options every subcommand takes, before or after its name: ``--debug``
(tracebacks of internal failures, Python warnings shown) and ``-q/--quiet``
(no progress on stderr). Option errors are one line too, with a did-you-mean
for a misspelt option, choice or command.
"""

from __future__ import annotations

import argparse
import difflib
import importlib
import re
import sys
import traceback
import warnings
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from . import progress
from .commands import Infeasible
from .errors import InputError

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT, EXIT_INFEASIBLE = 0, 1, 2, 3

#: Each command and the module of :mod:`planmpc.commands` that registers it.
COMMANDS = {
    "problems": "problem_cmds",
    "check": "problem_cmds",
    "body": "problem_cmds",
    "plan": "plan",
    "compare": "compare",
    "simulate": "simulate",
    "bound": "bound",
    "experiment": "experiment",
    "demo": "experiment",
    "sweep": "sweep",
    "bench": "bench",
}
#: The command modules, in the order ``--help`` lists them.
COMMAND_MODULES = tuple(dict.fromkeys(COMMANDS.values()))

#: The main job, run by a bare ``planmpc``.
DEFAULT_COMMAND = ("demo",)

_INVALID_CHOICE = re.compile(r"invalid choice: '(?P<got>[^']*)' \(choose from (?P<choices>.*)\)")


def version() -> str:
    """The installed package's version (importlib.metadata), else the source tree's."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as dist_version

    try:
        return dist_version("planmpc")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree that is not installed
        from . import __version__

        return __version__


class _VersionAction(argparse.Action):
    """``--version``: the version looked up only when asked (importlib.metadata costs ~50 ms a start)."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS, default: Any = argparse.SUPPRESS, help: str = "show program's version number and exit") -> None:
        super().__init__(option_strings=option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any, option_string: str | None = None) -> None:
        print(f"planmpc {version()}")  # on stdout, as argparse's own version action
        parser.exit()


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line with a did-you-mean, exit status 2."""

    def error(self, message: str) -> NoReturn:
        m = _INVALID_CHOICE.search(message)
        if m:
            choices = re.findall(r"'([^']*)'", m.group("choices"))
            hint = difflib.get_close_matches(m.group("got"), choices, n=1)
            if hint:
                message += f" (did you mean {hint[0]!r}?)"
        self.exit(EXIT_INPUT, f"planmpc: error: {self.prog}: {message} (see '{self.prog} --help')\n")


def _add_common(p: argparse.ArgumentParser, *, top: bool) -> None:
    """``--debug`` and ``-q/--quiet``; on the subcommands they only override when given."""
    default: Any = False if top else argparse.SUPPRESS
    p.add_argument("--debug", action="store_true", default=default, help="show tracebacks of internal failures and Python warnings")
    p.add_argument("-q", "--quiet", action="store_true", default=default, help="no progress messages on stderr")


def named_command(argv: Sequence[str]) -> str | None:
    """The command ``argv`` names (its first word that is not an option, if a known command), else None.

    The top-level options take no values, so the first such word is the command.
    """
    word = next((a for a in argv if not a.startswith("-")), None)
    return word if word in COMMANDS else None


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser of the ``planmpc`` command.

    With ``argv`` naming a command (:func:`named_command`), only that command's module is registered:
    the other modules' imports are a tenth of a fresh process's start-up (about 10 ms) and a run of one
    command parses nothing of theirs. Otherwise (no argv, ``--help``, no command, an unknown one, which
    gets a did-you-mean from the full list) every command is.
    """
    parser = _Parser(
        prog="planmpc",
        description="Motion planning and model predictive control of differential-drive mobile robots.",
    )
    parser.add_argument("--version", action=_VersionAction)
    _add_common(parser, top=True)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    command = None if argv is None else named_command(argv)
    for name in COMMAND_MODULES if command is None else (COMMANDS[command],):
        importlib.import_module(f"planmpc.commands.{name}").register(sub)
    for p in sub.choices.values():
        _add_common(p, top=False)
    parser.set_defaults(_subparsers=sub)
    return parser


def _option_strings(p: argparse.ArgumentParser) -> list[str]:
    return [o for action in p._actions for o in action.option_strings]


def _parse(parser: argparse.ArgumentParser, argv: list[str]) -> argparse.Namespace:
    """Parse ``argv``; an unknown option is reported by its subcommand with the closest known one."""
    args, extras = parser.parse_known_args(argv)
    if extras:
        sub = args._subparsers
        target = sub.choices.get(args.command, parser) if args.command else parser
        unknown = next((e for e in extras if e.startswith("-")), extras[0])
        word = "option" if unknown.startswith("-") else "argument"
        hint = difflib.get_close_matches(unknown.split("=")[0], _option_strings(target), n=1, cutoff=0.6)
        extra = f" (did you mean {hint[0]}?)" if hint else ""
        target.error(f"unrecognized {word} {unknown}{extra}")
    return args


def _showwarning_one_line(message: Any, category: type[Warning], filename: str, lineno: int, file: Any = None, line: Any = None) -> None:
    """Warnings as one line ``planmpc: warning: ...``; numpy's floating-point noise is dropped."""
    text = str(message).replace("\n", " ")
    if issubclass(category, RuntimeWarning) and " encountered in " in text:
        return
    print(f"planmpc: warning: {text}", file=sys.stderr)


def _showwarning_full(message: Any, category: type[Warning], filename: str, lineno: int, file: Any = None, line: Any = None) -> None:
    """With ``--debug``: every warning in Python's own format, on stderr."""
    sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``planmpc`` command; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv)
    try:
        args = _parse(parser, argv)
        if args.command is None:
            args = _parse(parser, [*argv, *DEFAULT_COMMAND])
    except SystemExit as exc:  # --help, --version, or an option error (already printed, one line)
        return exc.code if isinstance(exc.code, int) else EXIT_INPUT
    func: Callable[[argparse.Namespace], int] = args.func
    quiet_before = progress.QUIET
    progress.set_quiet(args.quiet)
    try:
        with warnings.catch_warnings():
            if args.debug:
                warnings.simplefilter("default")
                warnings.showwarning = _showwarning_full
            else:
                warnings.showwarning = _showwarning_one_line
            return func(args)
    except InputError as exc:
        print(f"planmpc: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except Infeasible as exc:
        print(f"planmpc: infeasible: {str(exc).replace(chr(10), ' ')}", file=sys.stderr)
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
            text = str(exc).replace("\n", " ")
            print(f"planmpc: internal error: {type(exc).__name__}: {text} (run with --debug for the traceback)", file=sys.stderr)
        return EXIT_INTERNAL
    finally:
        progress.set_quiet(quiet_before)


if __name__ == "__main__":
    raise SystemExit(main())
