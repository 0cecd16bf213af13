"""The stretch of path a clairvoyant bound looks at, and its grid (numpy only).

The window starts at the first patch's start s0, the instant a wheel touches
it (on the path both wheels project to the axle's arc length), and ends
:attr:`BoundOptions.after` metres past the last patch's end, or earlier where
the nominal plan slows below :attr:`BoundOptions.v_cut` for the stop at the
path's end (the spatial formulation divides by the speed). The grid has every
section, patch and load boundary as a node (curvature, friction and mass
properties are constant on each interval), intervals of at most
:attr:`BoundOptions.ds`, and a total count rounded up to a size of
:data:`GRID_SIZES`, so that sweeps reuse a few built programs.

A patch met while the nominal plan is slower than ``v_cut`` (a start on the
patch) moves the window's start to where the plan first reaches ``v_cut``;
the state there is then left free (:attr:`Window.free_start`), which only
widens the set of motions the bound considers.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ..body import MassProperties
from ..planning.pieces import breakpoints
from ..planning.trajectory import Trajectory
from ..problem import Problem
from ..surface import Patch

FloatArray = NDArray[np.float64]

SideslipModel = Literal["free", "tyre", "none"]
WindowMode = Literal["first", "each"]
#: The sideslip models of :attr:`BoundOptions.sideslip`.
SIDESLIP_MODELS: tuple[SideslipModel, ...] = ("free", "tyre", "none")
#: The window modes of :attr:`BoundOptions.windows`.
WINDOW_MODES: tuple[WindowMode, ...] = ("first", "each")

#: Grid sizes a program is built for: a geometric ladder (ratio 2^(1/4)) rounded up to multiples of 8.
GRID_SIZES: tuple[int, ...] = tuple(sorted({int(8 * math.ceil(16 * 2 ** (k / 4) / 8)) for k in range(48)}))
#: Breakpoints closer than this (m) are merged.
MERGE_TOL = 1e-6


@dataclass(frozen=True)
class BoundOptions:
    """Settings shared by the robot and point-mass bounds.

    Attributes
    ----------
    ds : largest grid interval (m)
    after : distance past the last patch's end the window runs on (m), to get back on the path
    v_cut : speed of the nominal plan (m/s) below which the window stops before the path's end
    v_min : least progress speed along the path ds/dt (m/s) the motion must keep
    yaw_steps : let the robot's yaw rate step at section junctions inside the window by at most the
        path's own step at the current speed (the planners' model does; a relaxation) instead of only at s0
    terminal : require the motion to end back on the path (e = chi = w = 0, r = u kappa) no faster than the plan
    motors : impose the motors' current and voltage limits (robot bound)
    sideslip : how the robot's axle may slide sideways (robot bound): ``"free"`` (default) with any forces
        inside the friction circles, ``"tyre"`` as tyres whose force opposes their slip allow it, ``"none"``
        not at all (w = 0, the planners' model); see :mod:`.robot_ocp`
    windows : ``"first"`` (default): one window from the first patch, knowing every patch from there on;
        ``"each"``: one window per group of patches (a patch that starts within ``after`` of the group's
        end joins it), each from the plan's state at its first patch and knowing only its own patches;
        the bound is the largest (valid only for controllers that are back on the plan at each group)
    lead_in : the yaw rate at s0 may be the plan's at any point of the last ``lead_in`` metres before s0 or
        just after it (m): the controllers round the plan's yaw-rate steps at junctions into ramps
    motion_limits : also keep the problem's motion limits (robot bound: ``|dr/dt| <= alpha_max``,
        ``|r| <= omega_max``, ``u <= v_max``, and no yaw-rate steps at junctions): the least error of any
        controller that keeps the limits it is given, as the planners and the NMPC do (False: physics only)
    regularisation : weight (m) of the controls' mean square (in units of g) added to the objective;
        it moves the optimum by at most its own value at the optimum
    tol : ipopt's tolerance
    max_iter : ipopt's iteration limit
    mu_strategy : ipopt's barrier update: ``"monotone"`` (default; on the sweeps' free-sliding bounds it
        took a third to a half of the time of ``"adaptive"``, whose quality-function probes cost more
        per iteration than they save here) or ``"adaptive"``
    """

    ds: float = 0.05
    after: float = 4.0
    v_cut: float = 0.3
    v_min: float = 0.05
    yaw_steps: bool = True
    terminal: bool = True
    motors: bool = True
    sideslip: SideslipModel = "free"
    lead_in: float = 0.5
    windows: WindowMode = "first"
    motion_limits: bool = False
    regularisation: float = 1e-6
    tol: float = 1e-8
    max_iter: int = 500
    mu_strategy: Literal["monotone", "adaptive"] = "monotone"


@dataclass(frozen=True)
class EntryState:
    """A robot's state where its wheels touch the first patch, in place of the nominal plan's.

    Attributes
    ----------
    speed : body-frame forward speed u of the axle midpoint (m/s), > 0
    yaw_rate : yaw rate r (rad/s)
    offset : lateral offset e from the path (m, + left)
    heading_error : heading minus the path's heading (rad)
    lateral_velocity : body-frame lateral velocity w of the axle midpoint (m/s)
    """

    speed: float
    yaw_rate: float
    offset: float = 0.0
    heading_error: float = 0.0
    lateral_velocity: float = 0.0


class WindowError(Exception):
    """A window the formulation cannot hold (the bound's status is ``failed`` with this message)."""


@dataclass(frozen=True)
class Window:
    """The window and its grid.

    Attributes
    ----------
    s : node arc lengths (m), shape (N + 1,)
    kappa : path curvature per interval (1/m), shape (N,)
    mu : true friction coefficient per interval (-), shape (N,)
    mass : per interval (m, x_g, y_g, h, I_zz) with the loads on board (kg, m, m, m, kg m^2), shape (N, 5)
    props : the same as mass properties, one per interval
    kappa_step : curvature step at each node, after minus before (1/m), shape (N + 1,); node 0: the
        range of the curvatures over the lead-in and just after s[0], highest minus lowest
    steps : nodes where the yaw rate may step (node 0 always, when its curvature steps), shape (N + 1,)
    plan_v : nominal plan's speed at the nodes (m/s), shape (N + 1,)
    plan_a : nominal plan's acceleration at the interval midpoints (m/s^2), shape (N,)
    entry_speed : plan speed at s[0] (m/s)
    kappa_before : the lowest curvature over the lead-in and just after s[0] (1/m): the yaw rate at
        s[0] lies between entry_speed times it and times it plus kappa_step[0]
    free_start : whether the state at s[0] is free (a patch met below ``v_cut``)
    patch_start : the first patch's start (m), at or before s[0]
    """

    s: FloatArray
    kappa: FloatArray
    mu: FloatArray
    mass: FloatArray
    props: tuple[MassProperties, ...]
    kappa_step: FloatArray
    steps: NDArray[np.bool_]
    plan_v: FloatArray
    plan_a: FloatArray
    entry_speed: float
    kappa_before: float
    free_start: bool
    patch_start: float

    @property
    def n(self) -> int:
        """Number of intervals N."""
        return len(self.kappa)

    @property
    def ds(self) -> FloatArray:
        """Interval lengths (m), shape (N,)."""
        return np.diff(self.s)

    def offset_box(self, margin: float, box: float) -> tuple[FloatArray, FloatArray]:
        """Bounds on the lateral offset e at the nodes (m), shape (N + 1,) each: within ``box`` of the path
        and ``1 - kappa e >= margin`` on the intervals on both sides (away from the centres of curvature)."""
        lo, hi = np.full(self.n + 1, -box), np.full(self.n + 1, box)
        for side, kappa in ((slice(None, -1), self.kappa), (slice(1, None), self.kappa)):
            with np.errstate(divide="ignore"):
                limit = (1.0 - margin) / kappa
            hi[side] = np.where(kappa > 0, np.minimum(hi[side], limit), hi[side])
            lo[side] = np.where(kappa < 0, np.maximum(lo[side], limit), lo[side])
        return lo, hi


def patch_span(problem: Problem) -> tuple[float, float] | None:
    """First patch start and last patch end (m), clipped to the path; None without a patch on it."""
    length = problem.path.length
    spans = [
        (max(p.s_start, 0.0), min(p.s_end, length))
        for p in problem.surface.patches
        if min(p.s_end, length) - max(p.s_start, 0.0) > MERGE_TOL
    ]
    if not spans:
        return None
    return min(a for a, _ in spans), max(b for _, b in spans)


def _crossings(traj: Trajectory, v_cut: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Segment start and end arc lengths and speeds of a constant-acceleration plan."""
    T = traj.duration_k
    s0, s1 = traj.s0, traj.segment_end_s
    v1 = traj.v0 + traj.a0 * T + 0.5 * traj.jerk * T * T
    return s0, s1, np.stack([traj.v0, v1])


def patch_groups(problem: Problem, after: float) -> list[tuple[Patch, ...]]:
    """The patches on the path in groups: a patch that starts within ``after`` (m) of a group's end joins it."""
    length = problem.path.length
    on = sorted(
        (p for p in problem.surface.patches if min(p.s_end, length) - max(p.s_start, 0.0) > MERGE_TOL),
        key=lambda p: p.s_start,
    )
    groups: list[list[Patch]] = []
    for patch in on:
        if groups and patch.s_start <= max(q.s_end for q in groups[-1]) + after:
            groups[-1].append(patch)
        else:
            groups.append([patch])
    return [tuple(g) for g in groups]


def _first_reaching(traj: Trajectory, s_from: float, v_cut: float) -> float | None:
    """First s >= s_from where the plan's speed is at least v_cut, None if never."""
    if float(traj.at_s(s_from).v) >= v_cut:
        return s_from
    s0, s1, v = _crossings(traj, v_cut)
    for k in np.flatnonzero((s1 > s_from) & (v[1] >= v_cut)):
        v_in, a = float(v[0, k]), float(traj.a0[k])
        if v_in >= v_cut or a <= 0:
            return max(float(s0[k]), s_from)
        return max(float(s0[k]) + (v_cut**2 - v_in**2) / (2 * a), s_from)
    return None


def _last_reaching(traj: Trajectory, v_cut: float) -> float:
    """Largest s where the plan's speed is at least v_cut (the path's end if it ends faster); 0 if never."""
    s0, s1, v = _crossings(traj, v_cut)
    if v[1, -1] >= v_cut:
        return float(s1[-1])
    above = np.flatnonzero(v[0] >= v_cut)
    if len(above) == 0:
        return 0.0
    k = int(above[-1])
    v_in, a = float(v[0, k]), float(traj.a0[k])
    if a >= 0:
        return float(s1[k])
    return float(min(s1[k], s0[k] + (v_cut**2 - v_in**2) / (2 * a)))


def grid_size(needed: int) -> int:
    """The smallest size of :data:`GRID_SIZES` that holds ``needed`` intervals (``needed`` beyond the ladder)."""
    for n in GRID_SIZES:
        if n >= needed:
            return n
    return needed


def _share_intervals(lengths: FloatArray, ds: float) -> NDArray[np.intp]:
    """Intervals per piece: at least ceil(length / ds) each, the total rounded up to a grid size,
    the extra ones given to the pieces with the longest intervals."""
    count = np.maximum(1, np.ceil(lengths / ds - 1e-9)).astype(int)
    extra = grid_size(int(count.sum())) - int(count.sum())
    heap = [(-lengths[i] / count[i], i) for i in range(len(lengths))]
    heapq.heapify(heap)
    for _ in range(extra):
        _, i = heapq.heappop(heap)
        count[i] += 1
        heapq.heappush(heap, (-lengths[i] / count[i], i))
    return count


def build_window(problem: Problem, trajectory: Trajectory, options: BoundOptions) -> Window | None:
    """The window of ``problem`` for the nominal plan ``trajectory``; None when no patch lies on the path.

    Raises
    ------
    WindowError
        When the plan is slower than ``v_cut`` on the whole stretch the window would cover.
    """
    span = patch_span(problem)
    if span is None:
        return None
    first, last = span
    path = problem.path
    start = _first_reaching(trajectory, first, options.v_cut)
    end = min(last + options.after, _last_reaching(trajectory, options.v_cut), path.length)
    if start is None or end - start < 10 * MERGE_TOL:
        raise WindowError(
            f"the nominal plan is slower than {options.v_cut:g} m/s from the first patch (s = {first:.4g} m) to where "
            "the window would end: the spatial formulation needs motion"
        )
    cuts = breakpoints(problem)
    cuts = cuts[(cuts > start + MERGE_TOL) & (cuts < end - MERGE_TOL)]
    edges = np.concatenate([[start], cuts, [end]])
    count = _share_intervals(np.diff(edges), options.ds)
    nodes = [np.linspace(a, b, k + 1)[:-1] for a, b, k in zip(edges[:-1], edges[1:], count)]
    s = np.concatenate([*nodes, [end]])
    mid = 0.5 * (s[:-1] + s[1:])
    section = path.section_index(mid)
    kappa = path.curvatures[section].astype(float)
    mu = problem.surface.mu_at_s(mid)
    piece_mid = 0.5 * (edges[:-1] + edges[1:])
    piece_of = np.repeat(np.arange(len(count)), count)
    props = [problem.mass_properties_at(float(m)) for m in piece_mid]
    mass = np.array([[p.mass, *p.cog, p.yaw_inertia] for p in props])[piece_of]
    # The yaw rate at s0 may be anything the plan's curvature takes over the lead-in (and just after s0).
    sec = path.section_index(np.array([max(start - options.lead_in, 0.0), start]))
    lead = np.append(path.curvatures[sec[0] : sec[1] + 1], kappa[0])
    before = float(np.min(lead))
    kappa_step = np.zeros(len(s))
    kappa_step[0] = float(np.max(lead)) - before
    kappa_step[1:-1] = kappa[1:] - kappa[:-1]
    steps = kappa_step != 0.0
    if not options.yaw_steps:
        steps[1:] = False
    sample = trajectory.at_s(s)
    plan_v = np.asarray(sample.v, dtype=float)
    plan_a = np.asarray(trajectory.at_s(mid).a, dtype=float)
    return Window(
        s=s,
        kappa=kappa,
        mu=np.asarray(mu, dtype=float),
        mass=mass,
        props=tuple(props[i] for i in piece_of),
        kappa_step=kappa_step,
        steps=steps,
        plan_v=plan_v,
        plan_a=plan_a,
        entry_speed=float(plan_v[0]),
        kappa_before=before,
        free_start=start > first + MERGE_TOL,
        patch_start=first,
    )
