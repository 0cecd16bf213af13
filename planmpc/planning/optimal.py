"""The traction-aware time-optimal velocity profile.

The profile is the fastest one on an arc-length grid (N intervals, every
piece boundary on the grid, constant acceleration per interval) that keeps
every limit of :mod:`.constraints` at both ends of every interval: the speed,
yaw-rate and wheel-speed caps, |a| <= a_max, |a kappa| <= alpha_max inside
sections, both driven wheels' friction circles with the lateral force split
between them (mu(s) from the surface and its patches, loads on board from
the problem), and the motors' current and voltage. Two solvers share these
constraint objects and must agree: ``fast`` (the default; backward and
forward reachability passes, :mod:`.reachability`, compiled from C where a
compiler is available, :mod:`.passes_c`) and ``exact``
(the convex program in b = v^2 solved by ipopt, :mod:`.optimal_exact`).

Modelling choice: on a curve the speed stays at or below the cornering cap
(the friction set's ``b_corner``): the highest speed at which the robot can
hold the curve and still speed up or slow down by
:data:`~.constraints.friction.CORNER_MARGIN` mu g. Above it the admissible
accelerations shrink to a sliver around the set's highest point, where their
bounds have infinite slopes; leaving the sliver out keeps both solvers well
conditioned and costs at most 0.05% of the cornering speed on the bundled
problems. Both solvers use the cap, so they solve the same problem.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..problem import Problem
from .constraints import AccelBox, Constraint, SpeedCap, build_constraints

# The grid sizes and solver names live in .grid (the command line names them without importing the
# solvers); they stay importable from here.
from .grid import DEFAULT_GRID, INTERVALS_PER_PIECE, OPTIMAL_SOLVERS, Grid, OptimalSolver, auto_grid, build_grid  # noqa: F401
from .pieces import Pieces, build_pieces
from .reachability import GridProfile, Passes, solve_fast, standstill_check
from .result import PlanStatus, SectionTable, VelocityPlan
from .trajectory import Trajectory

if TYPE_CHECKING:
    from .optimal_exact import ExactSolver

#: Builds a caller's limit on the path pieces: a :class:`~.constraints.Constraint` subclass (their
#: constructors take ``(problem, pieces)``) or any callable of that signature.
ConstraintFactory = Callable[[Problem, Pieces], Constraint]

FloatArray = NDArray[np.float64]

#: |a| (m/s^2) below which an interval counts as cruising in the section table.
_CRUISE_TOL = 1e-6


@dataclass(frozen=True)
class OptimalSetup:
    """Everything the solvers need for one problem and grid size.

    Attributes
    ----------
    problem, pieces, grid : the problem, its pieces and the grid
    constraints : every limit, on the pieces
    """

    problem: Problem
    pieces: Pieces
    grid: Grid
    constraints: tuple[Constraint, ...]

    @staticmethod
    def build(problem: Problem, n: int | None = None, extra_constraints: Sequence[ConstraintFactory] = ()) -> OptimalSetup:
        """Pieces, constraints and a grid of ``n`` intervals for ``problem`` (None: :func:`auto_grid`).

        ``extra_constraints`` are built on the same pieces and kept after the problem's own limits.
        """
        pieces = build_pieces(problem)
        n = auto_grid(len(pieces)) if n is None else n
        constraints = build_constraints(problem, pieces) + tuple(make(problem, pieces) for make in extra_constraints)
        return OptimalSetup(problem, pieces, build_grid(pieces, n), constraints)

    def solve(self, solver: OptimalSolver = "fast", exact_solver: ExactSolver | None = None, passes: Passes = "auto") -> GridProfile:
        """The grid profile by the chosen solver (``exact_solver``: the caller's, else the module's; ``passes``: the fast solver's)."""
        b0, b1 = self.problem.v_start**2, self.problem.v_end**2
        if solver == "fast":
            return solve_fast(self.grid, self.constraints, b0, b1, passes)  # it checks standstill itself
        stuck = standstill_check(self.constraints)
        if stuck:
            return GridProfile(PlanStatus.INFEASIBLE, stuck)
        if solver == "exact":
            from .optimal_exact import DEFAULT_SOLVER

            return (exact_solver or DEFAULT_SOLVER).solve(self.grid, self.constraints, b0, b1)
        raise ValueError(f"solver must be one of {OPTIMAL_SOLVERS}, got {solver!r}")


def plan_optimal(
    problem: Problem,
    grid: int | None = None,
    solver: OptimalSolver = "fast",
    *,
    extra_constraints: Sequence[ConstraintFactory] = (),
    exact_solver: ExactSolver | None = None,
    passes: Passes = "auto",
) -> VelocityPlan:
    """The traction-aware time-optimal profile of ``problem``.

    Parameters
    ----------
    problem
        The problem.
    grid
        Number of grid intervals N (at least the number of pieces); None:
        :func:`auto_grid` (1000, or four per piece on paths with more than
        250 pieces).
    solver
        ``"fast"`` (reachability passes) or ``"exact"`` (ipopt).
    extra_constraints
        The caller's limits, kept with the problem's own (toppra-style): each builds a
        :class:`~.constraints.Constraint` on the path pieces (see :mod:`.constraints.base` for
        writing one; both solvers take any :class:`~.constraints.SpeedCap`,
        :class:`~.constraints.AccelBox` or :class:`~.constraints.PointConstraint`). Check the
        result against them with ``check_profile(problem, trajectory, constraints)``, the
        constraints of :meth:`OptimalSetup.build` with the same factories.
    exact_solver
        An :class:`~.optimal_exact.ExactSolver` the caller holds (its own options and cache of
        built programs); None: the module's.
    passes
        The fast solver's passes: ``"auto"`` (compiled where they can run, else numpy) or
        ``"numpy"`` (the reference implementation); ``info["passes"]`` says which ran.

    Returns
    -------
    VelocityPlan
        ``profile="optimal"``; INFEASIBLE (e.g. v_start above what friction
        allows, or v_end unreachable) or FAILED with the reason otherwise.
        ``solve_ms`` is the wall time without the one-off build of the exact
        program (``info["build_ms"]``).
    """
    t0 = time.perf_counter()
    setup = OptimalSetup.build(problem, grid, extra_constraints)
    result = setup.solve(solver, exact_solver, passes)
    info: dict[str, Any] = {
        "grid": setup.grid.n,
        "solver": solver,
        "passes": result.passes or None,
        "pieces": len(setup.pieces),
        "iterations": dict(result.iterations),
        "build_ms": result.timing.get("build_ms", 0.0),
    }

    def elapsed() -> float:
        return 1e3 * (time.perf_counter() - t0) - info["build_ms"]

    if result.status is not PlanStatus.OK:
        return VelocityPlan("optimal", result.status, result.message, solve_ms=elapsed(), info=info)
    v = np.sqrt(result.b)
    if np.any(v[:-1] + v[1:] <= 0.0):
        k = int(np.flatnonzero(v[:-1] + v[1:] <= 0.0)[0])
        return VelocityPlan(
            "optimal",
            PlanStatus.INFEASIBLE,
            f"the robot cannot move off s = {setup.grid.s[k]:.4g} m: no limit admits an acceleration from rest there",
            solve_ms=elapsed(),
            info=info,
        )
    trajectory = grid_trajectory(problem, setup.grid, v)
    sections = section_table(setup, v)
    junction_v = np.sqrt(np.interp(problem.path.boundaries, setup.grid.s, result.b))
    return VelocityPlan("optimal", PlanStatus.OK, "", trajectory, sections, junction_v, elapsed(), info)


def grid_trajectory(problem: Problem, grid: Grid, v: FloatArray) -> Trajectory:
    """The trajectory of node speeds ``v`` (N + 1,): constant acceleration on each interval.

    b = v^2 linear in s on an interval is exactly constant acceleration in
    time; the interval takes 2 ds / (v_j + v_{j+1}).
    """
    durations = 2.0 * grid.ds / (v[:-1] + v[1:])
    return Trajectory.from_constant_acceleration(
        problem.path, problem.robot.track, problem.robot.wheel_radius, grid.s[:-1], v[:-1], v[1:], durations
    )


def section_table(setup: OptimalSetup, v: FloatArray) -> SectionTable:
    """The per-section regions of a grid profile: distance and time accelerating, cruising, braking.

    ``v_cap`` is the section's lowest speed cap (speed, yaw rate, wheel speed,
    cornering), ``a_limit`` its acceleration bound (a_max, alpha_max R).
    """
    grid, problem = setup.grid, setup.problem
    path = problem.path
    n_sec = len(path)
    sec_of_piece = setup.pieces.section
    cap = np.full(len(setup.pieces), np.inf)
    box = np.full(len(setup.pieces), np.inf)
    for c in setup.constraints:
        if isinstance(c, SpeedCap) or c.name == "friction":
            cap = np.minimum(cap, c.b_cap())
        if isinstance(c, AccelBox):
            lo, hi = c.box()
            box = np.minimum(box, np.minimum(-lo, hi))
    # every section holds at least one piece: the per-section minima are finite where the caps are
    b_cap = np.full(n_sec, np.inf)
    np.minimum.at(b_cap, sec_of_piece, cap)
    v_cap = np.sqrt(b_cap)
    a_limit = np.full(n_sec, np.inf)
    np.minimum.at(a_limit, sec_of_piece, box)
    ds = grid.ds
    a = (v[1:] ** 2 - v[:-1] ** 2) / (2.0 * ds)
    dt = 2.0 * ds / (v[:-1] + v[1:])
    first = np.searchsorted(grid.s, path.boundaries[:-1], side="left")
    last = np.searchsorted(grid.s, path.boundaries[1:], side="left")
    # The grid's intervals run in order along the path, so each section's are one run of them: sums and
    # maxima over the runs (sections with no interval keep 0).
    sec = sec_of_piece[grid.piece]
    runs = np.flatnonzero(np.concatenate([[True], sec[1:] != sec[:-1]]))
    accel, cruise, decel = a > _CRUISE_TOL, np.abs(a) <= _CRUISE_TOL, a < -_CRUISE_TOL
    sums = np.zeros((6, n_sec))
    sums[:, sec[runs]] = np.add.reduceat(np.stack([ds * accel, ds * cruise, ds * decel, dt * accel, dt * cruise, dt * decel]), runs, axis=1)
    v_peak = np.zeros(n_sec)
    v_peak[sec[runs]] = np.maximum.reduceat(np.maximum(v[:-1], v[1:]), runs)
    return SectionTable(
        curvature=path.curvatures.copy(),
        length=path.section_lengths.copy(),
        v_cap=v_cap,
        a_limit=a_limit,
        v_entry=v[first],
        v_peak=v_peak,
        v_exit=v[np.minimum(last, len(v) - 1)],
        d_accel=sums[0],
        d_cruise=sums[1],
        d_decel=sums[2],
        t_accel=sums[3],
        t_cruise=sums[4],
        t_decel=sums[5],
    )
