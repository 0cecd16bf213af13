"""ruckig: the cross-check of the heuristic, and a jerk-limited profile.

Cross-check (jerk = inf). Each section alone, as a 1-DoF ruckig problem from
(0, v_in, 0) to (L_i, v_out, 0) under the section's speed cap and acceleration
bound, is solved time-optimally by ruckig; its durations must equal the
heuristic's (the heuristic is time-optimal for these bounds).

Jerk-limited profile. Sections are chained with zero acceleration at every
junction (ruckig's intermediate waypoints need its cloud service in the free
build, so the chaining is done here). A jerk limit J makes a speed change
take longer and farther: changing speed monotonically from v1 to v2 with zero
acceleration at both ends needs, for dv = |v2 - v1|,

- ``T = dv / a + a / J`` when dv >= a^2 / J (the acceleration saturates), else
  ``T = 2 sqrt(dv / J)``,
- distance ``(v1 + v2) / 2 * T`` (the S-curve is point-symmetric).

The junction speeds of the heuristic are lowered by the same two passes as
the paper's, with this jerk-limited reach in place of sqrt(v^2 + 2 a L), so
they are never above a cap, and then each section is solved by ruckig with
(c_i, a_i, J). With J = inf the reach is the paper's and the profile is the
heuristic's, exactly.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..problem import Problem
from .bounds import problem_bounds
from .heuristic import plan_heuristic
from .result import PlanStatus, SectionTable, VelocityPlan
from .trajectory import Trajectory

FloatArray = NDArray[np.float64]

#: Junction speeds are kept this fraction below the jerk-limited reach, so that
#: ruckig's own feasibility tolerance is never the deciding margin.
_REACH_MARGIN = 1e-9


def _solver() -> tuple[Any, Any, Any]:  # ruckig's objects (the package has no type information)
    from ruckig import InputParameter, Ruckig
    from ruckig import Trajectory as RuckigTrajectory

    return Ruckig(1), InputParameter(1), RuckigTrajectory(1)


def _calculate(otg: Any, inp: Any, out: Any, L: float, v_in: float, v_out: float, cap: float, acc: float, jerk: float, vmin: float) -> bool:
    from ruckig import Result, RuckigError

    inp.current_position = [0.0]
    inp.current_velocity = [min(v_in, cap)]
    inp.current_acceleration = [0.0]
    inp.target_position = [L]
    inp.target_velocity = [min(v_out, cap)]
    inp.target_acceleration = [0.0]
    inp.max_velocity = [cap]
    inp.min_velocity = [vmin]
    inp.max_acceleration = [acc]
    inp.max_jerk = [jerk]
    try:
        ok = otg.calculate(inp, out) in (Result.Working, Result.Finished)
    except RuckigError:
        return False
    return ok and min(out.profiles[0][0].v) >= -1e-9


#: Relative slack of section length for the last attempt (see :func:`_solve_section`).
_LENGTH_SLACK = 1e-9


def _solve_section(otg: Any, inp: Any, out: Any, L: float, v_in: float, v_out: float, cap: float, acc: float, jerk: float) -> bool:
    """One section (0, v_in, 0) -> (L, v_out, 0) into ``out``; True when ruckig found a forward profile.

    When the exit speed is exactly the reachable one (the section accelerates
    or brakes all along, the common case of the paper's passes), ruckig may
    reject the problem by rounding or return a reversing profile. The
    attempts: min_velocity 0, then ruckig's default -cap, then the length
    with a relative slack of 1e-9 (the time changes by about as much). A
    profile that reverses (v < 0) is never accepted.
    """
    for length, vmin in ((L, 0.0), (L, -cap), (L * (1 + _LENGTH_SLACK), 0.0)):
        if _calculate(otg, inp, out, length, v_in, v_out, cap, acc, jerk, vmin):
            return True
    return False


def ruckig_section_durations(
    lengths: ArrayLike, v_in: ArrayLike, v_out: ArrayLike, v_cap: ArrayLike, a_limit: ArrayLike, jerk: float = math.inf
) -> FloatArray:
    """ruckig's time-optimal duration (s) of each section solved alone, shape (n,).

    NaN where ruckig reports no solution (so a cross-check fails loudly).
    """
    otg, inp, out = _solver()
    L, a, b, c, acc = (np.asarray(x, dtype=float) for x in (lengths, v_in, v_out, v_cap, a_limit))
    durations = np.empty(len(L))
    for i in range(len(L)):
        ok = _solve_section(otg, inp, out, L[i], a[i], b[i], c[i], acc[i], jerk)
        durations[i] = out.duration if ok else np.nan
    return durations


def speed_change(v1: ArrayLike, v2: ArrayLike, acc: ArrayLike, jerk: float) -> tuple[FloatArray, FloatArray]:
    """Time (s) and distance (m) of the fastest monotone speed change v1 -> v2 with zero end accelerations."""
    v1, v2, acc = (np.asarray(x, dtype=float) for x in (v1, v2, acc))
    dv = np.abs(v2 - v1)
    if math.isinf(jerk):
        T = dv / acc
    else:
        T = np.where(dv >= acc * acc / jerk, dv / acc + acc / jerk, 2.0 * np.sqrt(dv / jerk))
    return T, 0.5 * (v1 + v2) * T


def jerk_limited_reach(v_from: float, length: float, cap: float, acc: float, jerk: float) -> float:
    """Highest speed (m/s, <= cap) reachable from ``v_from`` within ``length`` (m), zero end accelerations.

    Closed form of :func:`speed_change`'s distance = length: with x = sqrt(dv),
    the unsaturated case is the cubic ``x^3 + 2 v_from x - length sqrt(J) = 0``
    (one positive root, Cardano); the saturated case (dv >= a^2 / J) is a
    quadratic in dv.
    """
    if math.isinf(jerk):
        return min(cap, math.sqrt(v_from * v_from + 2.0 * acc * length))
    p, q = 2.0 * v_from, -length * math.sqrt(jerk)
    root = math.sqrt(q * q / 4.0 + p**3 / 27.0)
    u = math.cbrt(-q / 2.0 + root)
    x = u - p / (3.0 * u) if u > 0 else 0.0
    for _ in range(2):  # Newton polish: Cardano cancels badly when v_from is large
        x -= (x**3 + p * x + q) / (3.0 * x * x + p) if (3.0 * x * x + p) > 0 else 0.0
    dv = x * x
    if dv >= acc * acc / jerk:
        qa, qb, qc = 1.0 / (2.0 * acc), v_from / acc + acc / (2.0 * jerk), v_from * acc / jerk - length
        disc = math.sqrt(max(qb * qb - 4.0 * qa * qc, 0.0))
        dv = 2.0 * -qc / (qb + disc) if qb + disc > 0 else 0.0  # stable root of qa dv^2 + qb dv + qc
    return min(cap, v_from + dv)


def plan_ruckig(problem: Problem, jerk: float | None = None) -> VelocityPlan:
    """Jerk-limited profile: sections chained through ruckig with zero acceleration at junctions.

    Parameters
    ----------
    problem
        The problem.
    jerk
        Jerk limit (m/s^3); None takes ``problem.limits.j_max``; ``math.inf``
        reproduces the heuristic.
    """
    t0 = time.perf_counter()
    J = problem.limits.j_max if jerk is None else float(jerk)
    if not J > 0:
        raise ValueError(f"jerk must be positive, got {J!r}")
    base = plan_heuristic(problem)
    if not base.ok:
        return VelocityPlan("ruckig", base.status, base.message, solve_ms=1e3 * (time.perf_counter() - t0), info={"jerk": J})
    bounds = problem_bounds(problem)
    L = problem.path.section_lengths
    n = len(L)
    v = base.junction_v.copy()
    if not math.isinf(J):
        shrink = 1.0 - _REACH_MARGIN
        for j in range(1, n + 1):  # operation 1 with the jerk-limited reach
            reach = jerk_limited_reach(float(v[j - 1]), float(L[j - 1]), float(bounds.v_cap[j - 1]), float(bounds.a_limit[j - 1]), J) * shrink
            v[j] = min(v[j], reach)
        if v[n] < problem.v_end * (1 - 1e-6):
            return _infeasible(problem, J, t0, f"v_end {problem.v_end:g} m/s cannot be reached with jerk {J:g} m/s^3")
        v[n] = min(v[n], problem.v_end)
        for j in range(n - 1, -1, -1):  # operation 2
            reach = jerk_limited_reach(float(v[j + 1]), float(L[j]), float(bounds.v_cap[j]), float(bounds.a_limit[j]), J) * shrink
            v[j] = min(v[j], reach)
        if v[0] < problem.v_start * (1 - 1e-6):
            return _infeasible(
                problem, J, t0, f"v_start {problem.v_start:g} m/s cannot be brought down in time with jerk {J:g} m/s^3"
            )
        v[0] = problem.v_start
    otg, inp, out = _solver()
    segs: list[tuple[float, float, float, float, float]] = []  # s0, v0, a0, jerk, duration
    for i in range(n):
        s_sec = float(problem.path.boundaries[i])
        if not _solve_section(otg, inp, out, float(L[i]), float(v[i]), float(v[i + 1]), float(bounds.v_cap[i]), float(bounds.a_limit[i]), J):
            return VelocityPlan(
                "ruckig", PlanStatus.FAILED, f"ruckig found no profile for section {i}", solve_ms=1e3 * (time.perf_counter() - t0)
            )
        prof = out.profiles[0][0]
        for k, dt in enumerate(prof.t):
            if dt > 0:
                segs.append((s_sec + prof.p[k], prof.v[k], prof.a[k], prof.j[k], dt))
    arr = np.array(segs)
    durations = arr[:, 4]
    trajectory = Trajectory(
        problem.path,
        problem.robot.track,
        problem.robot.wheel_radius,
        np.concatenate([[0.0], np.cumsum(durations)[:-1]]),
        durations,
        arr[:, 0],
        np.maximum(arr[:, 1], 0.0),
        arr[:, 2],
        arr[:, 3],
    )
    solve_ms = 1e3 * (time.perf_counter() - t0)
    sections = regions_from_trajectory(problem, trajectory, bounds.v_cap, bounds.a_limit)
    return VelocityPlan("ruckig", PlanStatus.OK, "", trajectory, sections, v, solve_ms, info={"jerk": J})


def _infeasible(problem: Problem, jerk: float, t0: float, message: str) -> VelocityPlan:
    return VelocityPlan("ruckig", PlanStatus.INFEASIBLE, message, solve_ms=1e3 * (time.perf_counter() - t0), info={"jerk": jerk})


def regions_from_trajectory(problem: Problem, trajectory: Trajectory, v_cap: FloatArray, a_limit: FloatArray) -> SectionTable:
    """Per-section regions of any trajectory: where it accelerates (a > 0), cruises (a = 0), brakes (a < 0).

    Constant-jerk segments whose acceleration changes sign are split at the
    zero crossing. ``v_peak`` is the highest speed on the section.
    """
    tol = 1e-9
    n = len(problem.path)
    d = np.zeros((n, 3))
    t = np.zeros((n, 3))
    peak = np.zeros(n)
    sec = trajectory.segment_section
    T, v0, a0, jk = trajectory.duration_k, trajectory.v0, trajectory.a0, trajectory.jerk
    for k in range(len(trajectory)):
        cuts = [0.0, T[k]]
        if jk[k] != 0:
            tz = -a0[k] / jk[k]
            if 0 < tz < T[k]:
                cuts.insert(1, tz)
        for ta, tb in zip(cuts[:-1], cuts[1:]):
            tm = 0.5 * (ta + tb)
            a_mid = a0[k] + jk[k] * tm
            dist = (v0[k] * tb + a0[k] * tb**2 / 2 + jk[k] * tb**3 / 6) - (v0[k] * ta + a0[k] * ta**2 / 2 + jk[k] * ta**3 / 6)
            col = 0 if a_mid > tol else (2 if a_mid < -tol else 1)
            d[sec[k], col] += dist
            t[sec[k], col] += tb - ta
            for tc in (ta, tb):
                peak[sec[k]] = max(peak[sec[k]], v0[k] + a0[k] * tc + jk[k] * tc * tc / 2)
    v_j = trajectory.at_s(problem.path.boundaries).v
    path = problem.path
    return SectionTable(
        path.curvatures, path.section_lengths, np.asarray(v_cap, dtype=float), np.asarray(a_limit, dtype=float),
        v_j[:-1], peak, v_j[1:], d[:, 0], d[:, 1], d[:, 2], t[:, 0], t[:, 1], t[:, 2],
    )
