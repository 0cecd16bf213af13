"""planmpc's benchmarks: solve times of the planners, the plant and the controllers.

Run them with ``planmpc bench [--quick] [--json]``. Each suite is a module of
this package with a function ``run(quick: bool) -> list[BenchResult]``; the
suites are listed in :data:`SUITES`. Speed goals live here, never in tests.
This directory (``benchmarks/`` at the repository's top level) installs as the
package ``planmpc.benchmarks``; ``baseline.json`` beside the suites is the
ratios CI judges against.
"""

from __future__ import annotations

import importlib

from .harness import BenchResult, format_table, progress

#: Suite modules of this package, in the order they run.
SUITES: tuple[str, ...] = (
    "suite_planning",
    "suite_optimal",
    "suite_plant",
    "suite_nmpc",
)


#: The suites' short names (``bench --only``): the module names without ``suite_``.
SUITE_NAMES: tuple[str, ...] = tuple(name.removeprefix("suite_") for name in SUITES)


def run_all(quick: bool = False, only: str | None = None) -> list[BenchResult]:
    """Run every suite, or only the one named ``only`` (one of :data:`SUITE_NAMES`).

    Raises
    ------
    ValueError
        For a name that is not a suite's.
    """
    if only is not None and only not in SUITE_NAMES:
        raise ValueError(f"expected one of {', '.join(SUITE_NAMES)}, got {only!r}")
    results: list[BenchResult] = []
    for name in SUITES:
        if only and name != f"suite_{only}":
            continue
        progress(f"suite {name} ({'quick' if quick else 'full'})")
        results.extend(importlib.import_module(f"{__name__}.{name}").run(quick))
    return results


__all__ = ["BenchResult", "SUITES", "SUITE_NAMES", "format_table", "run_all"]
