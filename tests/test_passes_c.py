"""The compiled passes (planning/passes.c) against the numpy passes, the reference implementation."""

from __future__ import annotations

import numpy as np
import pytest

from planmpc.loader import bundled_problems, load_problem
from planmpc.planning import passes_c
from planmpc.planning.optimal import OptimalSetup, plan_optimal
from planmpc.planning.reachability import solve_fast
from planmpc.planning.result import PlanStatus
from planmpc.scenarios.family import load_family

pytestmark = pytest.mark.skipif(passes_c.unavailable_reason() is not None, reason=f"compiled passes: {passes_c.unavailable_reason()}")

#: Scenarios of each family compared (seeds not used elsewhere in the tests).
RANDOM = [(family, i) for family in ("ice-on-curves", "wet-braking-zones", "loads", "mixed") for i in range(5000, 5050)]


def _total_time(ds: np.ndarray, b: np.ndarray) -> float:
    v = np.sqrt(np.maximum(b, 0.0))
    return float(np.sum(2.0 * ds / (v[:-1] + v[1:])))


def _compare(problem, grid=None) -> str:
    """Both passes on ``problem``; returns which ran in "auto" mode."""
    setup = OptimalSetup.build(problem, grid)
    b0, b1 = problem.v_start**2, problem.v_end**2
    ref = solve_fast(setup.grid, setup.constraints, b0, b1, passes="numpy")
    out = solve_fast(setup.grid, setup.constraints, b0, b1, passes="auto")
    assert out.status is ref.status, (problem.name, out.message, ref.message)
    if ref.status is not PlanStatus.OK:
        assert out.message == ref.message  # the numpy passes word the failure
        return out.passes
    assert out.passes == "compiled" and ref.passes == "numpy"
    assert abs(_total_time(setup.grid.ds, out.b) - _total_time(setup.grid.ds, ref.b)) <= 1e-9, problem.name
    assert np.max(np.abs(out.b - ref.b)) <= 1e-9 * max(1.0, float(np.max(ref.b))), problem.name
    return out.passes


@pytest.mark.parametrize("name", sorted(bundled_problems()))
@pytest.mark.parametrize("grid", [None, 2000])
def test_every_bundled_problem_matches_the_numpy_passes(name, grid):
    _compare(load_problem(name), grid)


def test_two_hundred_random_problems_match_the_numpy_passes():
    families = {name: load_family(name) for name in {f for f, _ in RANDOM}}
    ran = [_compare(families[family].scenario(i).problem) for family, i in RANDOM]
    assert len(ran) == 200 and ran.count("compiled") == 200  # every one feasible and settled in C


def test_plan_optimal_says_which_passes_ran(monkeypatch):
    problem = load_problem("icy-arcs")
    auto = plan_optimal(problem)
    numpy = plan_optimal(problem, passes="numpy")
    assert auto.info["passes"] == "compiled" and numpy.info["passes"] == "numpy"
    assert auto.trajectory.duration == pytest.approx(numpy.trajectory.duration, abs=1e-9)
    monkeypatch.setenv("PLANMPC_NO_COMPILE", "1")
    monkeypatch.setattr(passes_c, "_LIBRARY", [])
    assert passes_c.unavailable_reason() == "PLANMPC_NO_COMPILE is set"
    assert plan_optimal(problem).info["passes"] == "numpy"


def test_a_callers_point_constraint_leaves_the_numpy_passes_to_run():
    from planmpc.planning.constraints import FrictionCircles

    class Stricter(FrictionCircles):  # a subclass may change any of the set: passes.c does not know it
        name = "stricter"

    plan = plan_optimal(load_problem("icy-arcs"), extra_constraints=[Stricter])
    assert plan.ok and plan.info["passes"] == "numpy"


@pytest.mark.parametrize("ends", ["v_start = 3.0\nv_end = 0.0", "v_start = 0.0\nv_end = 3.0"])
def test_an_infeasible_problem_gets_the_numpy_passes_and_their_message(ends):
    from tests.problems import problem_from_toml

    # 1 m is too short to brake from (or speed up to) 3 m/s at a_max 1 m/s^2
    problem = problem_from_toml(
        f"name = 'short'\n[limits]\nv_max = 3.0\na_max = 1.0\n[path]\n{ends}\n[[path.sections]]\ntype = 'line'\nlength = 1.0\n"
    )
    _compare(problem)
    assert plan_optimal(problem).status is PlanStatus.INFEASIBLE


def _pointmass_reference(kappa, mu_g, ds, cap, b0, b1):
    """The same passes in Python, by bisection on each node's implicit condition."""
    n = len(ds)

    def amax(k, mg, b):
        return np.sqrt(max(mg * mg - (k * b) ** 2, 0.0))

    def largest(from_b, j, cap_j):
        hi = min(cap_j, from_b + 2 * ds[j] * amax(kappa[j], mu_g[j], from_b))
        if hi - 2 * ds[j] * amax(kappa[j], mu_g[j], hi) <= from_b:
            return hi
        lo = 0.0
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if mid - 2 * ds[j] * amax(kappa[j], mu_g[j], mid) <= from_b:
                lo = mid
            else:
                hi = mid
        return lo

    x = np.empty(n + 1)
    x[n] = b1
    for j in range(n - 1, -1, -1):
        x[j] = largest(x[j + 1], j, cap[j])
    y = np.empty(n + 1)
    y[0] = b0
    for j in range(n):
        y[j + 1] = largest(y[j], j, x[j + 1])
    return y


def test_the_point_mass_limit_passes_match_a_python_reference():
    rng = np.random.default_rng(7)
    n = 300
    kappa = np.repeat(rng.choice([0.0, 0.5, -1.0, 2.0], size=10), n // 10)
    mu_g = np.repeat(rng.uniform(1.5, 8.0, size=10), n // 10)
    ds = np.full(n, 0.02)
    cornering = np.where(kappa != 0, 0.999 * mu_g / np.maximum(np.abs(kappa), 1e-12), 4.0)
    cap_int = np.minimum(cornering, 4.0)
    cap = np.minimum(np.concatenate([cap_int, [np.inf]]), np.concatenate([[np.inf], cap_int]))
    b = passes_c.pointmass_passes(kappa, mu_g, ds, cap, 0.0, 0.0)
    ref = _pointmass_reference(kappa, mu_g, ds, cap, 0.0, 0.0)
    assert np.max(np.abs(b - ref)) <= 1e-9
    assert np.all(b <= cap + 1e-12) and b[0] == 0.0 and b[-1] == 0.0
