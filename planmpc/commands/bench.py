"""``planmpc bench``: solve-time benchmarks."""

from __future__ import annotations

import argparse

from . import print_json


def cmd_bench(args: argparse.Namespace) -> int:
    from ..benchmarks import format_table, run_all

    results = run_all(quick=args.quick, only=args.only)
    if args.json:
        print_json({"quick": args.quick, "benchmarks": [r.as_dict() for r in results]})
    else:
        print(format_table(results))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="solve-time benchmarks (median and p95 per call, ratios to baselines)")
    p.add_argument("--quick", action="store_true", help="the CI-sized run (fewer repetitions and sizes)")
    from ..benchmarks import SUITE_NAMES

    p.add_argument("--only", choices=SUITE_NAMES, help="run only this suite")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=cmd_bench)
