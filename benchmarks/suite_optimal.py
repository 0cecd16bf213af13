"""Time-optimal profile benchmarks: the fast passes against the exact ipopt solve, and plan_optimal as compare runs it.

Goals (issue 4): fast at N = 2000 under 30 ms and at least 10x faster than
exact at the same N; exact at N = 500 under 150 ms; the optimal profile of
``compare`` (fast, default grid) under 100 ms on a bundled problem. Both
solvers are timed on the same prebuilt setup (pieces, constraints, grid);
the exact program is built before timing (its build time is in the note).
Each timed solve does its own screening of the constraints (and the fast one
builds its interval model), so neither is helped by work done for the other.
"""

from __future__ import annotations

from functools import partial

from planmpc.loader import bundled_problems, load_problem
from planmpc.planning.optimal import DEFAULT_GRID, OptimalSetup, plan_optimal
from planmpc.planning.result import PlanStatus

from .harness import BenchResult, compare, measure, progress

#: The problem of the solver comparison: every arc icy, so the friction circles bind.
PROBLEM = "icy-arcs"


def _solved(setup: OptimalSetup, solver: str) -> object:
    res = setup.solve(solver)  # type: ignore[arg-type]
    if res.status is not PlanStatus.OK:
        raise RuntimeError(f"{solver} solve failed: {res.message}")
    return res


def run(quick: bool) -> list[BenchResult]:
    """Exact vs fast at N = 100, 500, 2000 on :data:`PROBLEM`; plan_optimal on every bundled problem."""
    results: list[BenchResult] = []
    problem = load_problem(PROBLEM)
    for n in (100, 500, 2000):
        setup = OptimalSetup.build(problem, n)
        progress(f"optimal exact vs fast, {PROBLEM}, N = {n}")
        build = _solved(setup, "exact").timing["build_ms"]  # type: ignore[attr-defined]
        runs = (3 if n == 2000 else 5) if quick else (10 if n == 2000 else 20)
        results.extend(
            compare(
                f"optimal fast passes, {PROBLEM}, N={n}",
                partial(_solved, setup, "fast"),
                f"optimal exact ipopt, {PROBLEM}, N={n}",
                partial(_solved, setup, "exact"),
                runs=runs,
                warmup=1,
                note="backward + forward Newton passes, numpy",
                baseline_note=f"program built once before timing ({build:.0f} ms)",
            )
        )
    r = measure(f"plan_optimal fast, N=2000, {PROBLEM}", lambda: plan_optimal(problem, 2000), runs=5 if quick else 20, warmup=1)
    results.append(BenchResult(r.name, r.median_ms, r.p95_ms, r.runs, note="end to end: setup, passes, trajectory, section table"))
    progress("plan_optimal as compare runs it")
    for name in sorted(bundled_problems()):
        p = load_problem(name)
        r = measure(
            f"plan_optimal fast, N={DEFAULT_GRID}, {name}",
            partial(plan_optimal, p),
            runs=5 if quick else 20,
            warmup=1,
        )
        results.append(BenchResult(r.name, r.median_ms, r.p95_ms, r.runs, note="setup, passes, trajectory, section table"))
    return results
