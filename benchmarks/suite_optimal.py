"""Time-optimal profile benchmarks: the fast passes against the exact ipopt solve, and plan_optimal as compare runs it.

Goals (issue 4): fast at N = 2000 under 30 ms and at least 10x faster than
exact at the same N; exact at N = 500 under 150 ms; the optimal profile of
``compare`` (fast, default grid) under 100 ms on a bundled problem. Both
solvers are timed on the same prebuilt setup (pieces, constraints, grid);
the exact program is built before timing (its build time is in the note).
Each timed solve does its own screening of the constraints (and the fast one
builds its interval model), so neither is helped by work done for the other.

The limit row (issue 14): the same node-by-node passes, compiled, on a point
mass whose one constraint is the friction circle, at N = 2000 on the
comparison problem's grid; the compiled passes of the full model, the fast
solve with them and with the numpy passes are timed against it (their ratio
to the limit). Without a C compiler those rows are left out and the suite says
why.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numpy as np

from planmpc.loader import bundled_problems, load_problem
from planmpc.planning import passes_c
from planmpc.planning.constraints.friction import CORNER_MARGIN
from planmpc.planning.grid import OptimalSolver
from planmpc.planning.optimal import DEFAULT_GRID, OptimalSetup, plan_optimal
from planmpc.planning.reachability import GridProfile, IntervalModel, Passes, solve_fast
from planmpc.planning.result import PlanStatus
from planmpc.quasistatic import GRAVITY

from .harness import BenchResult, compare, compare_to, measure, progress

#: The problem of the solver comparison: every arc icy, so the friction circles bind.
PROBLEM = "icy-arcs"


def _solved(setup: OptimalSetup, solver: OptimalSolver) -> GridProfile:
    res = setup.solve(solver)
    if res.status is not PlanStatus.OK:
        raise RuntimeError(f"{solver} solve failed: {res.message}")
    return res


def _fast(setup: OptimalSetup, passes: Passes) -> GridProfile:
    b0, b1 = setup.problem.v_start**2, setup.problem.v_end**2
    res = solve_fast(setup.grid, setup.constraints, b0, b1, passes=passes)
    if res.status is not PlanStatus.OK or res.passes != ("compiled" if passes == "auto" else "numpy"):
        raise RuntimeError(f"fast solve ({passes}) failed or ran other passes: {res.message or res.passes}")
    return res


def _limit_rows(setup: OptimalSetup, runs: int) -> list[BenchResult]:
    """The compiled point-mass passes (the limit) and the full model's passes and solves against it."""
    reason = passes_c.unavailable_reason()
    if reason is not None:
        progress(f"compiled passes unavailable ({reason}): the fast solver runs its numpy passes; no limit row")
        return [BenchResult("compiled passes unavailable", 0.0, 0.0, 0, note=reason)]
    grid, pieces = setup.grid, setup.pieces
    kappa = pieces.kappa[grid.piece]
    mu_g = pieces.mu[grid.piece] * GRAVITY
    v_max = setup.problem.limits.v_max
    margin = np.sqrt(1.0 - CORNER_MARGIN**2)
    cap_int = np.minimum(v_max**2, np.where(kappa != 0, margin * mu_g / np.maximum(np.abs(kappa), 1e-300), np.inf))
    node_cap = np.minimum(np.concatenate([cap_int, [np.inf]]), np.concatenate([[np.inf], cap_int]))
    b0, b1 = setup.problem.v_start**2, setup.problem.v_end**2
    limit: Callable[[], object] = partial(passes_c.pointmass_passes, kappa, mu_g, grid.ds, node_cap, b0, b1)
    model = IntervalModel(grid, setup.constraints)
    compiled = passes_c.compiled_model(model)
    if compiled is None:
        raise RuntimeError("the compiled passes do not apply to the comparison problem")
    stuck_at, piece_cap = compiled.prepare()
    if stuck_at != -1:
        raise RuntimeError("the compiled caps failed on the comparison problem")
    full_cap = np.minimum(np.concatenate([piece_cap[grid.piece], [np.inf]]), np.concatenate([[np.inf], piece_cap[grid.piece]]))

    def passes() -> object:
        done = compiled.passes(full_cap, b0, b1)
        if done.status != 0:
            raise RuntimeError(f"the compiled passes failed: {passes_c.STATUS_TEXT.get(done.status)}")
        return done

    n = grid.n
    return compare_to(
        f"limit: compiled point-mass passes, N={n}",
        limit,
        [
            (f"optimal compiled passes, {PROBLEM}, N={n}", passes, "both passes and the check in C, caps given"),
            (f"optimal fast solve, compiled passes, {PROBLEM}, N={n}", partial(_fast, setup, "auto"), "interval model, caps, passes"),
            (f"optimal fast solve, numpy passes, {PROBLEM}, N={n}", partial(_fast, setup, "numpy"), "the reference implementation"),
        ],
        runs=runs,
        warmup=1,
        baseline_note="friction circle a^2 + (kappa b)^2 <= (mu g)^2, same grid",
    )


def run(quick: bool) -> list[BenchResult]:
    """Exact vs fast at N = 100, 500, 2000 on :data:`PROBLEM`; plan_optimal on every bundled problem."""
    results: list[BenchResult] = []
    problem = load_problem(PROBLEM)
    for n in (100, 500, 2000):
        setup = OptimalSetup.build(problem, n)
        progress(f"optimal exact vs fast, {PROBLEM}, N = {n}")
        build = _solved(setup, "exact").timing["build_ms"]
        runs = (3 if n == 2000 else 5) if quick else (10 if n == 2000 else 20)
        results.extend(
            compare(
                f"optimal fast passes, {PROBLEM}, N={n}",
                partial(_solved, setup, "fast"),
                f"optimal exact ipopt, {PROBLEM}, N={n}",
                partial(_solved, setup, "exact"),
                runs=runs,
                warmup=1,
                note="backward + forward passes (compiled; numpy without a compiler)",
                baseline_note=f"program built once before timing ({build:.0f} ms)",
            )
        )
    progress(f"the compiled passes against the point-mass limit, {PROBLEM}, N = 2000")
    results.extend(_limit_rows(setup, 5 if quick else 20))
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
