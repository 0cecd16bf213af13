"""The one checker of any profile (heuristic, ruckig, optimal) against every physical limit.

It samples a :class:`~planmpc.planning.trajectory.Trajectory` densely, segment
by segment (both ends of every segment with that segment's own acceleration,
and points at most ``dt`` apart in between; on a segment of constant speed,
where every model is constant between piece boundaries, both sides of each
piece boundary instead), evaluates the project's models
there (:func:`planmpc.quasistatic.wheel_forces`,
:func:`planmpc.quasistatic.friction_use`, :mod:`planmpc.actuation`) and asks
every constraint (:mod:`.constraints`) for its usage, demand / limit. It does
not use the planners' affine fits, so it also checks them.

``violations`` maps each constraint name to its largest relative excess,
max(usage - 1, 0); ``friction_use_max`` is the largest friction use (above 1
the quasi-static model predicts slip). Usages are capped at
:data:`USAGE_CEILING` (a wheel that lifts off has an infinite friction use),
so every number is finite.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..actuation import wheel_torque
from ..problem import Problem
from ..quasistatic import WheelForces, wheel_forces
from .constraints import CONSTRAINT_NAMES, Constraint, DenseState, build_constraints
from .pieces import Pieces, build_pieces
from .trajectory import Trajectory

FloatArray = NDArray[np.float64]

#: Largest time step (s) between samples inside a segment.
DEFAULT_DT = 0.005
#: Most samples of one check: a longer profile is sampled more coarsely inside its segments (both ends
#: of every segment stay sampled), so that memory and time stay bounded (about 1 kB per sample).
MAX_SAMPLES = 1_000_000
#: Usage reported for an unbounded demand (a driven wheel without normal load has no friction at all).
USAGE_CEILING = 1e6
#: Samples are moved this far (m) into their segment to look up mu and the loads at segment ends.
_INSIDE = 1e-9
#: On steady segments, samples this far (m) before and after each piece boundary inside them.
_SIDE = 1e-7


@dataclass(frozen=True)
class ProfileCheck:
    """What the checker found on one profile.

    Attributes
    ----------
    friction_use_max : largest friction use over the samples (-)
    violations : constraint name -> largest relative excess (0 where none)
    usage_max : constraint name -> largest usage (demand / limit)
    s : arc length of the samples, ascending (m), shape (K,)
    friction_use : friction use at the samples, shape (K,)
    """

    friction_use_max: float
    violations: dict[str, float]
    usage_max: dict[str, float]
    s: FloatArray = field(repr=False)
    friction_use: FloatArray = field(repr=False)

    def worst(self) -> tuple[str, float]:
        """The constraint with the largest excess and that excess."""
        name = max(self.violations, key=self.violations.__getitem__)
        return name, self.violations[name]


def sample_step(trajectory: Trajectory, dt: float = DEFAULT_DT) -> float:
    """``dt``, or the larger step that keeps a check of ``trajectory`` within :data:`MAX_SAMPLES` samples."""
    budget = MAX_SAMPLES - 2 * len(trajectory)
    if budget <= 0 or trajectory.duration / dt <= budget:
        return dt
    return trajectory.duration / budget


def dense_state(problem: Problem, trajectory: Trajectory, pieces: Pieces, dt: float = DEFAULT_DT) -> DenseState:
    """Samples of ``trajectory`` with the models evaluated (see the module docstring)."""
    T = trajectory.duration_k
    dt = sample_step(trajectory, dt)
    # On a segment of constant speed (a = 0, no jerk; inside one section, so constant curvature too)
    # every model is constant between piece boundaries: its ends and both sides of each piece
    # boundary inside it are all the samples it needs, and the largest usage is the same.
    steady = (trajectory.a0 == 0.0) & (trajectory.jerk == 0.0)
    count = np.where(steady, 2, np.maximum(2, np.ceil(T / dt).astype(int) + 1))
    seg = np.repeat(np.arange(len(T)), count)
    start = np.repeat(np.cumsum(count) - count, count)
    frac = (np.arange(len(seg)) - start) / np.repeat(count - 1, count)
    tau = frac * T[seg]
    seg, tau = _with_piece_sides(trajectory, pieces, steady, seg, tau)
    v0, a0, j, s0 = trajectory.v0[seg], trajectory.a0[seg], trajectory.jerk[seg], trajectory.s0[seg]
    s = s0 + tau * (v0 + tau * (a0 / 2 + tau * j / 6))
    v = np.maximum(v0 + tau * (a0 + tau * j / 2), 0.0)
    a = a0 + tau * j
    s_end = trajectory.segment_end_s[seg]
    mid = 0.5 * (s0 + s_end)
    s_in = np.clip(s, np.minimum(s0 + _INSIDE, mid), np.maximum(s_end - _INSIDE, mid))
    kappa = trajectory.segment_curvature[seg]
    section = trajectory.segment_section[seg]
    mu = problem.surface.mu_at_s(s_in)
    piece = pieces.index(s_in)
    # One evaluation of the models per distinct set of carried loads.
    distinct = sorted(set(pieces.props), key=pieces.props.index)
    group = np.array([distinct.index(pieces.props[p]) for p in range(len(pieces))])[piece]
    names = ("fx_r", "fx_l", "fy", "n_r", "n_l", "n_c", "omega_r", "omega_l", "omega_dot_r", "omega_dot_l")
    cols = {k: np.empty(len(s)) for k in names}
    for g, props in enumerate(distinct):
        sel = group == g
        f = wheel_forces(problem.robot, props, v[sel], a[sel], kappa[sel])
        for k in names:
            cols[k][sel] = np.broadcast_to(getattr(f, k), (int(sel.sum()),))
    forces = WheelForces(**cols)
    robot = problem.robot
    return DenseState(
        problem=problem,
        s=s,
        v=v,
        a=a,
        kappa=kappa,
        section=section,
        mu=mu,
        forces=forces,
        props=tuple(distinct),
        group=group,
        torque_r=wheel_torque(robot, forces.fx_r, forces.omega_r, forces.omega_dot_r),
        torque_l=wheel_torque(robot, forces.fx_l, forces.omega_l, forces.omega_dot_l),
    )


def _with_piece_sides(
    trajectory: Trajectory, pieces: Pieces, steady: NDArray[np.bool_], seg: NDArray[np.intp], tau: FloatArray
) -> tuple[NDArray[np.intp], FloatArray]:
    """``(seg, tau)`` plus, on the steady segments that cross piece boundaries, a sample just before
    and one just after each (:data:`_SIDE` m), ordered by segment and time."""
    moving = np.flatnonzero(steady & (trajectory.v0 > 0.0))
    s0, s1 = trajectory.s0[moving], trajectory.segment_end_s[moving]
    first = np.searchsorted(pieces.start, s0, side="right")
    last = np.searchsorted(pieces.start, s1, side="left")
    n = np.maximum(last - first, 0)
    if not n.any():
        return seg, tau
    owner = np.repeat(moving, n)
    k = np.repeat(first, n) + np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
    offset = pieces.start[k] - trajectory.s0[owner]
    v = trajectory.v0[owner]
    length = trajectory.segment_end_s[owner] - trajectory.s0[owner]
    sides = np.concatenate([np.clip(offset - _SIDE, 0.0, length), np.clip(offset + _SIDE, 0.0, length)]) / np.concatenate([v, v])
    seg = np.concatenate([seg, owner, owner])
    tau = np.concatenate([tau, sides])
    order = np.lexsort((tau, seg))
    return seg[order], tau[order]


def check_profile(
    problem: Problem,
    trajectory: Trajectory,
    constraints: tuple[Constraint, ...] | None = None,
    dt: float = DEFAULT_DT,
) -> ProfileCheck:
    """Check ``trajectory`` against every limit of ``problem``.

    Parameters
    ----------
    problem
        The problem the trajectory is for.
    trajectory
        Any profile along ``problem.path``.
    constraints
        The limits (built from the problem when not given).
    dt
        Largest time step between samples (s); widened on profiles so long
        that it would need more than :data:`MAX_SAMPLES` samples.
    """
    if constraints is None:
        pieces = build_pieces(problem)
        constraints = build_constraints(problem, pieces)
    else:
        pieces = constraints[0].pieces
    dense = dense_state(problem, trajectory, pieces, dt)
    usage = {
        c.name: np.minimum(np.nan_to_num(c.usage(dense), nan=USAGE_CEILING, posinf=USAGE_CEILING), USAGE_CEILING)
        for c in constraints
    }
    # The problem's own limits in their documented order, then a caller's (plan_optimal's extra_constraints).
    names = [n for n in CONSTRAINT_NAMES if n in usage] + [n for n in usage if n not in CONSTRAINT_NAMES]
    usage_max = {name: float(np.max(usage[name])) for name in names}
    violations = {name: max(u - 1.0, 0.0) for name, u in usage_max.items()}
    order = np.argsort(dense.s, kind="stable")
    friction = usage["friction"]
    return ProfileCheck(
        friction_use_max=float(np.max(friction)),
        violations=violations,
        usage_max=usage_max,
        s=dense.s[order],
        friction_use=friction[order],
    )
