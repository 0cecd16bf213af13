"""``planmpc bench``: solve-time benchmarks, and their ratios judged against a baseline."""

from __future__ import annotations

import argparse
import json
import math

from . import print_json

#: Exit status of ``bench --compare`` when a ratio regressed beyond ``--max-slowdown``.
EXIT_REGRESSED = 4


def cmd_bench(args: argparse.Namespace) -> int:
    from ..benchmarks import format_table, run_all
    from ..benchmarks.regression import Verdict, baseline_document, compare_ratios, format_changes, load_ratios, ratios_of, regressed, results_of
    from ..errors import InputError
    from ..files import check_writable, write_text_atomic

    factor = args.max_slowdown
    if not (math.isfinite(factor) and factor > 1.0):
        raise InputError(f"expected a slowdown factor above 1, got {factor!r}", key="--max-slowdown")
    baseline = load_ratios(args.compare)[0] if args.compare else None  # a bad baseline fails before any work
    if args.save_baseline:
        check_writable(args.save_baseline, key="--save-baseline")
    if args.results:
        _, doc = load_ratios(args.results)
        results = results_of(doc, args.results)
        quick = bool(doc.get("quick", args.quick))
    else:
        results = run_all(quick=args.quick, only=args.only)
        quick = args.quick
    changes = compare_ratios(ratios_of(results), baseline, factor) if baseline is not None else None
    if args.save_baseline:
        write_text_atomic(args.save_baseline, json.dumps(baseline_document(results, quick, factor), indent=2) + "\n")
    if args.json:
        out: dict[str, object] = {"quick": quick, "benchmarks": [r.as_dict() for r in results]}
        if changes is not None:
            out["comparison"] = [
                {"name": c.name, "baseline_ratio": c.baseline_ratio, "ratio": c.ratio, "change": c.change, "verdict": c.verdict.value}
                for c in changes
            ]
        print_json(out)
    else:
        print(format_table(results))
        if changes is not None:
            print(f"\nagainst {args.compare}:\n")
            print(format_changes(changes, factor))
    if changes is None:
        return 0
    # An entry of the baseline that this run lacks (renamed, or its suite gone) would be judged no more: it
    # fails too, unless --only ran part of the suites on purpose.
    missing = [c for c in changes if c.verdict is Verdict.MISSING] if args.only is None else []
    return EXIT_REGRESSED if regressed(changes) or missing else 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="solve-time benchmarks (median and p95 per call, ratios to baselines)")
    p.add_argument("--quick", action="store_true", help="the CI-sized run (fewer repetitions and sizes)")
    from ..benchmarks import SUITE_NAMES

    p.add_argument("--only", choices=SUITE_NAMES, help="run only this suite")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument(
        "--compare", metavar="FILE",
        help="judge each ratio against a baseline file (or a saved 'bench --json'); exit status 4 when one grew by "
        "more than --max-slowdown or (without --only) one of the baseline's entries is missing",
    )
    p.add_argument("--max-slowdown", type=float, default=2.0, metavar="F", help="the growth of a ratio that fails --compare (default 2)")
    p.add_argument("--save-baseline", metavar="FILE", help="write this run's ratios as a baseline file")
    p.add_argument("--results", metavar="FILE", help="take the results from a saved 'bench --json' instead of running")
    p.set_defaults(func=cmd_bench)
