"""The paper's two-operation profile: hand-checked cases, properties on random problems, ruckig cross-check."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings

from planmpc.geometry import ArcSpec, LineSpec, build_path
from planmpc.loader import load_problem
from planmpc.planning import PlanStatus, plan_heuristic, problem_bounds, two_pass
from planmpc.planning.ruckig_profile import ruckig_section_durations
from planmpc.problem import PathSpec, Problem

from .strategies import problems


def make(specs, v_start=0.0, v_end=0.0) -> Problem:
    spec = PathSpec(v_start=v_start, v_end=v_end, sections=tuple(specs))
    return Problem(name="t", path_spec=spec, path=build_path((0, 0), 0.0, spec.sections))


def test_paper_fig4_by_hand():
    plan = plan_heuristic(load_problem("paper-fig4"))
    assert plan.ok
    line1, arc, line2 = plan.sections
    # arc of R 0.75: cap 2 * 0.75 = 1.5 m/s, a bound 1.5 * 0.75 = 1.125 m/s^2
    assert arc.v_cap == pytest.approx(1.5) and arc.a_limit == pytest.approx(1.125)
    assert (arc.v_entry, arc.v_exit) == pytest.approx((1.5, 1.5))
    # line 1: 0 -> 2 m/s in 4/3 m, brake 2 -> 1.5 m/s in (4 - 2.25) / 3 m
    assert line1.d_accel == pytest.approx(4 / 3)
    assert line1.d_decel == pytest.approx(1.75 / 3)
    assert line1.d_cruise == pytest.approx(4 - 4 / 3 - 1.75 / 3)
    assert line1.t_accel == pytest.approx(4 / 3) and line1.t_decel == pytest.approx(1 / 3)
    # line 2 (3 m): 1.5 -> 2 m/s then down to 0
    assert line2.v_peak == pytest.approx(2.0)
    assert plan.total_time == pytest.approx(sum(s.duration for s in plan.sections))


def test_single_section_without_cruise():
    plan = plan_heuristic(make([LineSpec(length=1.0)]))
    (sec,) = plan.sections
    peak = math.sqrt(1.5 * 1.0)  # sqrt((2 a L + 0 + 0) / 2)
    assert sec.v_peak == pytest.approx(peak)
    assert sec.d_cruise == pytest.approx(0.0, abs=1e-12)
    assert plan.total_time == pytest.approx(2 * peak / 1.5)


def test_infeasible_start_speed():
    plan = plan_heuristic(make([LineSpec(length=0.5)], v_start=2.0, v_end=0.0))
    assert plan.status is PlanStatus.INFEASIBLE
    assert "v_start 2 m/s cannot be brought down" in plan.message
    assert plan.trajectory is None


def test_infeasible_end_speed_and_caps():
    plan = plan_heuristic(make([LineSpec(length=0.5)], v_end=2.0))
    assert plan.status is PlanStatus.INFEASIBLE and "v_end 2 m/s cannot be reached" in plan.message
    plan = plan_heuristic(make([ArcSpec(radius=0.5, turn=1.0)], v_start=1.5))
    assert plan.status is PlanStatus.INFEASIBLE and "exceeds the speed cap 1 m/s of section 0" in plan.message


def test_vectorised_passes_match_the_paper_loops():
    rng = np.random.default_rng(3)
    for _ in range(200):
        n = int(rng.integers(1, 30))
        L, c, a = rng.uniform(0.1, 5, n), rng.uniform(0.2, 2, n), rng.uniform(0.2, 2, n)
        v0 = float(rng.uniform(0, c[0])) * float(rng.integers(0, 2))
        v_end = 0.0
        res = two_pass(L, c, a, v0, v_end)
        # the paper's two operations, written as loops
        v = np.empty(n + 1)
        v[0] = v0
        caps = np.concatenate([[v0], np.minimum(c[:-1], c[1:]), [v_end]])
        for j in range(1, n + 1):
            v[j] = min(caps[j], math.sqrt(v[j - 1] ** 2 + 2 * a[j - 1] * L[j - 1]))
        for j in range(n - 1, -1, -1):
            v[j] = min(v[j], math.sqrt(v[j + 1] ** 2 + 2 * a[j] * L[j]))
        if v[0] < v0 - 1e-12:
            assert res.status is PlanStatus.INFEASIBLE
        else:
            np.testing.assert_allclose(res.junction_v, v, rtol=1e-10, atol=1e-12)


@given(problems())
@settings(max_examples=300)
def test_profile_properties(problem: Problem):
    plan = plan_heuristic(problem)
    assume(plan.ok)
    traj = plan.trajectory
    bounds = problem_bounds(problem)
    sec = traj.segment_section
    # no cap or acceleration bound exceeded, anywhere in a segment (v is monotone within one)
    v_end_seg = traj.v0 + traj.a0 * traj.duration_k
    assert np.all(np.maximum(traj.v0, v_end_seg) <= bounds.v_cap[sec] * (1 + 1e-12) + 1e-12)
    assert np.all(np.abs(traj.a0) <= bounds.a_limit[sec] * (1 + 1e-9))
    # speed continuous across segments and junctions
    np.testing.assert_allclose(v_end_seg[:-1], traj.v0[1:], atol=1e-7)
    # distance integrates to the path length; ends met
    assert traj.segment_end_s[-1] == pytest.approx(problem.path.length, rel=1e-9, abs=1e-9)
    dist = np.sum(traj.duration_k * (traj.v0 + v_end_seg) / 2)
    assert dist == pytest.approx(problem.path.length, rel=1e-9)
    assert traj.v0[0] == pytest.approx(problem.v_start, abs=1e-12)
    assert v_end_seg[-1] == pytest.approx(problem.v_end, abs=1e-7)
    # junction speeds within both neighbours' caps
    jv = plan.junction_v
    assert np.all(jv[1:-1] <= np.minimum(bounds.v_cap[:-1], bounds.v_cap[1:]) + 1e-12)
    # ruckig (jerk = inf), section by section, takes the same time
    durations = ruckig_section_durations(problem.path.section_lengths, jv[:-1], jv[1:], bounds.v_cap, bounds.a_limit)
    np.testing.assert_allclose(durations, plan.sections.durations, rtol=1e-6)


def reachable_interval(lengths, caps, accel, v_start, v_end, steps: int = 64):
    """Brute-force oracle: march the set of reachable speeds forward along s, step by step.

    Independent of the planner's two passes: no backward pass, no cumulative
    minima. The set of squared speeds reachable at s (from v_start, |a| <= a_i,
    v <= the caps) is an interval [lo, hi]: accelerating at the bound raises hi,
    braking at the bound lowers lo, the caps clip hi; a lo above a cap means the
    robot cannot slow down in time. Junctions are capped by both neighbours, as
    in the paper. Returns (lo, hi) at the end in m/s, or None when no speed
    survives on the way.
    """
    lo = hi = v_start * v_start
    n = len(lengths)
    for i in range(n):
        cap_in = caps[i] if i == 0 else min(caps[i - 1], caps[i])
        if lo > cap_in**2 * (1 + 1e-12):
            return None
        hi = min(hi, cap_in**2)
        ds = lengths[i] / steps
        for _ in range(steps):
            hi = min(hi + 2 * accel[i] * ds, caps[i] ** 2)
            lo = max(lo - 2 * accel[i] * ds, 0.0)
            if lo > caps[i] ** 2 * (1 + 1e-12):
                return None
    cap_end = caps[-1] ** 2
    if lo > cap_end * (1 + 1e-12):
        return None
    return math.sqrt(lo), math.sqrt(min(hi, cap_end))


def test_feasibility_verdict_matches_brute_force_reachability():
    """The planner is feasible exactly when the brute-force oracle reaches v_end from v_start (both ways)."""
    rng = np.random.default_rng(11)
    compared = {True: 0, False: 0}
    near = 0
    for k in range(800):
        n = int(rng.integers(1, 6))
        L, c, a = rng.uniform(0.1, 4.0, n), rng.uniform(0.3, 2.5, n), rng.uniform(0.2, 2.5, n)
        if k % 2:
            c[-1] = 5.0  # the end speed limited by the acceleration, not by the last cap
        v_start, v_end = (float(x) * float(rng.integers(0, 2)) for x in rng.uniform(0.0, 3.0, 2))
        oracle = reachable_interval(L, c, a, v_start, v_end)
        if oracle is not None and k % 4 == 1:  # an end speed within 8 % of the fastest reachable one, either side
            v_end = oracle[1] * float(rng.uniform(0.92, 1.08))
            near += 1
        res = two_pass(L, c, a, v_start, v_end)
        if oracle is not None:
            lo, hi = oracle
            # skip the boundary cases that the tolerances of either side may decide differently
            tol = 1e-6 * max(1.0, v_end)
            if abs(v_end - hi) < tol or (lo > 0 and abs(v_end - lo) < tol):
                continue
            feasible = lo <= v_end <= hi
        else:
            feasible = False
        if res.status is PlanStatus.OK:
            assert feasible, (L, c, a, v_start, v_end, oracle)
        else:
            assert not feasible, (L, c, a, v_start, v_end, oracle, res.message)
        compared[feasible] += 1
    assert compared[True] >= 250 and compared[False] >= 250 and sum(compared.values()) >= 780, compared
    assert near >= 150


def test_infeasible_end_speed_just_out_of_reach_and_just_within():
    """v_end within 0.1 % of the fastest reachable end speed is feasible; 0.1 % above it is not."""
    L, c, a = np.array([2.0, 1.0]), np.array([3.0, 3.0]), np.array([1.0, 1.0])
    reach = math.sqrt(2 * 1.0 * 3.0)  # accelerating at 1 m/s^2 over 3 m from rest
    assert two_pass(L, c, a, 0.0, 0.999 * reach).status is PlanStatus.OK
    assert two_pass(L, c, a, 0.0, 1.001 * reach).status is PlanStatus.INFEASIBLE
    brake = math.sqrt(2 * 1.0 * 3.0)  # braking from v_start to rest over 3 m
    assert two_pass(L, c, a, 0.999 * brake, 0.0).status is PlanStatus.OK
    assert two_pass(L, c, a, 1.001 * brake, 0.0).status is PlanStatus.INFEASIBLE
