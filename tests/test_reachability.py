"""The fast solver: the prefix scan, and the passes' solution is admissible and cannot be raised anywhere."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planmpc.planning.constraints import build_constraints
from planmpc.planning.grid import build_grid
from planmpc.planning.pieces import build_pieces
from planmpc.planning.reachability import IntervalModel, _Evaluator, interval_excess, min_affine_scan, solve_fast
from planmpc.planning.result import PlanStatus
from planmpc.surface import Patch, Surface

from .strategies import problems


@given(
    n=st.integers(1, 70),
    seed=st.integers(0, 10_000),
    y0=st.floats(0.0, 5.0),
)
@settings(max_examples=80)
def test_scan_equals_the_sequential_recurrence(n, seed, y0):
    rng = np.random.default_rng(seed)
    cap = rng.uniform(0.0, 5.0, n)
    p = rng.uniform(0.0, 2.0, n)
    q = rng.uniform(-1.0, 1.0, n)
    y, out = y0, []
    for k in range(n):
        y = min(cap[k], p[k] * y + q[k])
        out.append(y)
    np.testing.assert_allclose(min_affine_scan(cap, p, q, y0), out, rtol=1e-12, atol=1e-12)


def raisable_nodes(model: IntervalModel, b: np.ndarray, node_cap: np.ndarray, rel: float = 1e-6) -> np.ndarray:
    """Interior nodes whose b alone can be raised by ``rel`` without leaving the admissible set."""
    out = []
    for j in range(1, len(b) - 1):
        trial = b.copy()
        trial[j] += rel * max(1.0, b[j])
        if trial[j] <= node_cap[j] and interval_excess(model, trial) <= 1e-12:
            out.append(j)
    return np.array(out, dtype=int)


@st.composite
def slippery_problems(draw: st.DrawFn):
    """Random problems on a random floor with a random low-friction patch."""
    problem = draw(problems(max_sections=5))
    length = problem.path.length
    s0 = draw(st.floats(0.0, 0.8)) * length
    s1 = s0 + draw(st.floats(0.05, 0.5)) * (length - s0)
    surface = Surface(draw(st.floats(0.2, 1.0)), (Patch(s0, s1, draw(st.floats(0.08, 0.3))),))
    return dataclasses.replace(problem, surface=surface)


@given(problem=slippery_problems())
@settings(max_examples=25)
def test_solution_is_admissible_and_maximal(problem):
    pieces = build_pieces(problem)
    constraints = build_constraints(problem, pieces)
    grid = build_grid(pieces, max(80, len(pieces)))
    res = solve_fast(grid, constraints, problem.v_start**2, problem.v_end**2)
    if res.status is not PlanStatus.OK:
        assert res.status is PlanStatus.INFEASIBLE and res.message
        return
    model = IntervalModel(grid, constraints)
    assert interval_excess(model, res.b) <= 1e-7
    assert np.all(res.b <= res.node_cap * (1 + 1e-12))
    assert res.b[0] == pytest.approx(problem.v_start**2) and res.b[-1] == pytest.approx(problem.v_end**2)
    assert raisable_nodes(model, res.b, res.node_cap).size == 0


def test_start_above_the_cornering_speed_is_infeasible():
    from planmpc.geometry import ArcSpec, LineSpec, build_path
    from planmpc.problem import PathSpec, Problem

    spec = PathSpec(v_start=1.5, sections=(ArcSpec(radius=1.0, turn=1.5), LineSpec(length=3.0)))
    problem = Problem("icy-start", spec, build_path((0, 0), 0.0, spec.sections), surface=Surface(0.15))
    pieces = build_pieces(problem)
    res = solve_fast(build_grid(pieces, 100), build_constraints(problem, pieces), 1.5**2, 0.0)
    assert res.status is PlanStatus.INFEASIBLE
    assert "v_start 1.5 m/s exceeds the highest admissible speed" in res.message


@given(problem=slippery_problems(), seed=st.integers(0, 10_000))
@settings(max_examples=25)
def test_combined_interval_is_every_constraints_intersection(problem, seed):
    # The model folds the speed caps and acceleration boxes into one per-piece box; the answer must be
    # the plain intersection of every constraint's interval, at any b, above the caps included.
    pieces = build_pieces(problem)
    constraints = build_constraints(problem, pieces)
    model = IntervalModel(build_grid(pieces, max(80, len(pieces))), constraints)
    rng = np.random.default_rng(seed)
    piece = rng.integers(0, len(pieces), 60)
    b = rng.uniform(0.0, 6.0, 60)
    lo, hi = np.full(60, -np.inf), np.full(60, np.inf)
    for c in constraints:
        iv = c.interval(b, piece)
        lo, hi = np.maximum(lo, iv.lo), np.minimum(hi, iv.hi)
    got = model.combined(b, piece)
    empty = lo > hi
    assert np.array_equal(got.empty, empty)
    np.testing.assert_allclose(got.lo[~empty], lo[~empty], rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.hi[~empty], hi[~empty], rtol=0, atol=1e-9)


@given(problem=slippery_problems(), seed=st.integers(0, 10_000), side=st.sampled_from(["lower", "upper"]))
@settings(max_examples=25)
def test_cached_check_equals_the_full_evaluation_inside_its_range(problem, seed, side):
    # The solver's last check reuses the cache and locates only the ends inside [a_min, a_max]: clipped
    # to that range, its ends must be a full evaluation's.
    pieces = build_pieces(problem)
    constraints = build_constraints(problem, pieces)
    model = IntervalModel(build_grid(pieces, max(80, len(pieces))), constraints)
    rng = np.random.default_rng(seed)
    cap = np.minimum(model.piece_caps()[model.grid.piece], 6.0)
    cap = np.append(cap, cap[-1])
    b1 = rng.uniform(0.0, 1.0, model.grid.n + 1) * cap
    b2 = np.where(rng.random(len(b1)) < 0.5, b1, rng.uniform(0.0, 1.0, len(b1)) * cap)
    evaluator = _Evaluator(model, side)
    evaluator(b1)
    full = model.combined(b2[model.q_node], model.q_piece, side)
    a_min = rng.uniform(-3.0, 1.0, model.n_queries)
    a_max = a_min + rng.uniform(0.0, 3.0, model.n_queries)
    got = evaluator.check(b2, a_min, a_max)
    for name in ("lo", "hi"):
        want = np.clip(getattr(full, name), a_min, a_max)
        np.testing.assert_allclose(np.clip(getattr(got, name), a_min, a_max), want, rtol=0, atol=1e-9)
    assert np.array_equal(evaluator.b, np.maximum(b1[model.q_node], 0.0))  # the check left the cache alone
