"""``planmpc sweep``: every scenario of families or problems x controllers x seeds, resumable, on local cores or Dask."""

from __future__ import annotations

import argparse
import shlex
import sys

from . import print_json

DEFAULT_OUT = "planmpc-sweep"
DEFAULT_CONTROLLERS = "low,fixed,nmpc,combined"


def _controllers(text: str) -> tuple[str, ...]:
    from ..control.registry import CONTROLLER_NAMES
    from ..errors import InputError

    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise InputError("expected a comma-separated list of controllers, got none", key="--controllers")
    for n in names:
        if n not in CONTROLLER_NAMES:
            import difflib

            hint = difflib.get_close_matches(n, CONTROLLER_NAMES, n=1)
            extra = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise InputError(f"expected names from {', '.join(CONTROLLER_NAMES)}, got {n!r}{extra}", key="--controllers")
    if len(set(names)) != len(names):
        raise InputError(f"a controller is named twice in {text!r}", key="--controllers")
    return names


def cmd_sweep(args: argparse.Namespace) -> int:
    from ..errors import InputError
    from ..sweep.sources import parse_range, resolve_sources

    seeds = parse_range(args.seeds, "--seeds")
    picked = parse_range(args.scenarios, "--scenarios") if args.scenarios else None
    controllers = _controllers(args.controllers)
    if args.workers is not None and args.workers < 1:
        raise InputError(f"expected a positive number of workers, got {args.workers}", key="--workers")
    if args.emit:
        return _emit(args, picked)
    sources = resolve_sources(args.source, picked)
    from ..sweep.outputs import write_outputs
    from ..sweep.runner import SweepRequest, efficiency_line, run_sweep

    request = SweepRequest(tuple(sources), controllers, seeds, args.nmpc_mode)
    _interrupt_on_sigterm()
    outcome = run_sweep(request, args.out, workers=args.workers, scheduler=args.scheduler, progress=True)
    print(f"[sweep] {efficiency_line(outcome)}", file=sys.stderr, flush=True)
    command = "planmpc " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:2] == ["sweep"] else None
    summary, files = write_outputs(outcome, request, command=command, figures=not args.no_figures)
    print(f"[sweep] wrote {', '.join(f.name for f in files)} to {outcome.directory}/", file=sys.stderr, flush=True)
    if args.json:
        print_json(summary)
    else:
        from ..sweep.summary import summary_markdown

        print(summary_markdown(summary))
    if outcome.missing:
        print(f"planmpc: error: {outcome.missing} runs could not be finished (their workers kept dying); run the same "
              "command again to resume", file=sys.stderr)
        return 1
    return 0


def _interrupt_on_sigterm() -> None:
    """Let SIGTERM stop a sweep as Ctrl-C does (the workers are stopped, every finished run is on disk)."""
    import signal

    def handler(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    try:
        signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread (the command called from a thread): leave it
        pass


def _emit(args: argparse.Namespace, picked: tuple[int, int] | None) -> int:
    from pathlib import Path

    from ..errors import InputError
    from ..files import ensure_directory
    from ..scenarios import bundled_families, emit, load_family

    # Every source read (and judged) before the directory is made: bad input leaves nothing behind.
    families = []
    for name in args.source:
        if name not in bundled_families() and not Path(name).is_file():
            raise InputError("--emit writes the scenarios of families: expected a bundled family or a family file", file=name)
        families.append(load_family(name))
    directory = ensure_directory(args.emit)
    written = []
    for family in families:
        lo, hi = picked or (0, family.count)
        written += emit(family, range(lo, hi), directory)
    print(f"wrote {len(written)} problem files to {directory}/", file=sys.stderr)
    if args.json:
        print_json({"files": [str(f) for f in written]})
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="run controllers over scenario families or problems; resumable; local cores or a Dask cluster",
        description="Run every scenario of the SOURCEs (bundled families or family files, bundled problems or problem "
        "files) with every controller and seed; results are appended to OUT/results.jsonl as each run finishes, and "
        "a rerun with the same --out runs only what is missing.",
    )
    p.add_argument("source", nargs="+", metavar="SOURCE", help="a family (bundled name or file) or a problem (bundled name or file)")
    p.add_argument("--seeds", default="0:1", metavar="A:B", help="sensor-noise seeds A, A+1, ..., B-1 (default 0:1)")
    p.add_argument("--scenarios", metavar="A:B", help="only the scenarios with index A..B-1 of each family (default: all)")
    p.add_argument("--controllers", default=DEFAULT_CONTROLLERS, metavar="LIST", help=f"comma-separated controllers (default {DEFAULT_CONTROLLERS})")
    p.add_argument("--out", default=DEFAULT_OUT, metavar="DIR", help=f"output directory (default ./{DEFAULT_OUT})")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on an existing Dask cluster (tcp://HOST:PORT) instead of local processes")
    p.add_argument("--nmpc-mode", choices=("rti", "converged", "opti"), default="rti", help="how the NMPC controllers solve (default rti)")
    p.add_argument("--emit", metavar="DIR", help="write the families' scenarios as problem files into DIR and run nothing")
    p.add_argument("--no-figures", action="store_true", help="write the summary only")
    p.add_argument("--json", action="store_true", help="print summary.json on stdout and nothing else there")
    p.set_defaults(func=cmd_sweep)
