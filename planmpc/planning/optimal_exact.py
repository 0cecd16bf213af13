"""The exact time-optimal solver: the grid problem in b = v^2 as a nonlinear program, solved by ipopt.

The formulation of Verscheure et al. (2009) and Lipp & Boyd (2014): variables
b_0..b_N at the grid nodes (plus one lateral-force split per constraint
point for the friction circles), a_j = (b_{j+1} - b_j) / (2 ds_j), and the
objective

    T = sum_j 2 ds_j / (sqrt(b_j + eps) + sqrt(b_{j+1} + eps)),

convex in b (eps = :data:`~planmpc.planning.constraints.base.SQRT_EPS`
keeps the gradient finite at rest; it changes T by less than 1e-9 s per
interval). The constraints are those of :mod:`.reachability`: node bounds
from every constraint's cap, one acceleration row per interval for the boxes,
and every point constraint's rows at both ends of every interval. The
friction set is convex (second-order cones; written as squared circles with
n_i >= 0); the motors' driving sides are not (sqrt(b) terms), and ipopt takes
them exactly. The starting point is a gentle rate-limited profile under the
caps, not the fast solver's answer.

CasADi is imported here only, when an exact solve is asked for. The program
depends on the grid size alone (all physics enters as parameters), so it is
built once per N and cached (building takes seconds at N = 2000).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..quasistatic import GRAVITY
from .constraints import AccelBox, Constraint, NlpPoints, PointConstraint
from .constraints.base import SQRT_EPS
from .grid import Grid
from .reachability import GridProfile, rate_limited
from .result import PlanStatus


@dataclass(frozen=True)
class ExactOptions:
    """Settings of the ipopt solve.

    Attributes
    ----------
    tol : ipopt's convergence tolerance (-)
    max_iter : iteration limit
    screen : leave out the rows that cannot bind (see :class:`ExactSolver`)
    """

    tol: float = 1e-9
    max_iter: int = 1000
    screen: bool = True


@dataclass(frozen=True)
class _Layout:
    """Which rows of a point constraint the program holds: at points ``points`` (indices into 2N), rows ``rows``."""

    constraint: PointConstraint
    points: np.ndarray
    rows: tuple[bool, ...]

    @property
    def key(self) -> tuple[Any, ...]:
        c = self.constraint
        return (type(c).__name__, c.n_params, c.n_aux, self.points.tobytes(), self.rows)


@dataclass(frozen=True)
class _Program:
    """A built program: the solver and the layout of its variables and rows."""

    solver: Any
    n: int
    layouts: tuple[_Layout, ...]  # of the problem it was built for: only the structure is reused
    build_ms: float


class ExactSolver:
    """Builds the program once per structure, then solves it with new parameters.

    The structure is the grid size and which rows each point constraint
    needs where (:meth:`~.constraints.PointConstraint.nlp_screen`: rows that
    cannot bind inside the acceleration box and the speed caps are left out;
    ``ExactOptions.screen = False`` keeps them all). Every number enters as a
    parameter, so re-solving a problem, or one of the same structure, reuses
    the program. Holds only its options and the cache of built programs.
    """

    #: Programs kept (the oldest is dropped first): each holds a compiled CasADi function.
    MAX_PROGRAMS = 16

    def __init__(self, options: ExactOptions = ExactOptions()) -> None:
        self.options = options
        self._programs: dict[tuple[Any, ...], _Program] = {}

    def program(self, n: int, layouts: Sequence[_Layout]) -> _Program:
        """The program for ``n`` intervals and these row layouts (built on first use)."""
        key = (n, tuple(lay.key for lay in layouts))
        if key not in self._programs:
            while len(self._programs) >= self.MAX_PROGRAMS:
                self._programs.pop(next(iter(self._programs)))
            self._programs[key] = self._build(n, tuple(layouts))
        return self._programs[key]

    def _build(self, n: int, layouts: tuple[_Layout, ...]) -> _Program:
        import casadi as ca

        t0 = time.perf_counter()
        b = ca.SX.sym("b", n + 1)
        ds = ca.SX.sym("ds", n)
        a = (b[1:] - b[:-1]) / (2.0 * ds)
        b_pts = ca.vertcat(b[:-1], b[1:])
        a_pts = ca.vertcat(a, a)
        root = ca.sqrt(b + SQRT_EPS)
        sqrt_pts = ca.vertcat(root[:-1], root[1:])
        objective = ca.sum1(2.0 * ds / (root[:-1] + root[1:]))
        xs, ps, rows = [b], [ds], [a]
        for lay in layouts:
            c, idx = lay.constraint, [int(i) for i in lay.points]
            m = len(idx)
            prm = ca.SX.sym(f"p_{c.name}", m * c.n_params)
            aux = ca.SX.sym(f"aux_{c.name}", m * c.n_aux)
            pts = NlpPoints(
                a=a_pts[idx],
                b=b_pts[idx],
                sqrt_b=sqrt_pts[idx],
                params=ca.reshape(prm, m, c.n_params),
                aux=ca.reshape(aux, m, c.n_aux) if c.n_aux else None,
            )
            rows += [r for r, keep in zip(c.nlp_rows(pts), lay.rows) if keep]
            xs.append(aux)
            ps.append(prm)
        nlp = {"x": ca.vertcat(*xs), "p": ca.vertcat(*ps), "f": objective, "g": ca.vertcat(*rows)}
        opts = {
            "print_time": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.tol": self.options.tol,
            "ipopt.max_iter": self.options.max_iter,
            # Fewer iterations than the monotone default on these problems.
            "ipopt.mu_strategy": "adaptive",
            # b >= 0 exactly: sqrt(b + eps) must stay real.
            "ipopt.bound_relax_factor": 0.0,
            "show_eval_warnings": False,
        }
        solver = ca.nlpsol("time_optimal", "ipopt", nlp, opts)
        return _Program(solver, n, layouts, 1e3 * (time.perf_counter() - t0))

    def layouts(
        self, grid: Grid, constraints: Sequence[Constraint], a_lo: np.ndarray, a_hi: np.ndarray, node_cap: np.ndarray
    ) -> list[_Layout]:
        """The rows each point constraint needs, for intervals with boxes a_lo, a_hi (N,) and node caps (N + 1,)."""
        piece = np.concatenate([grid.piece, grid.piece])
        lo = np.concatenate([a_lo, a_lo])
        hi = np.concatenate([a_hi, a_hi])
        b_hi = np.concatenate([node_cap[:-1], node_cap[1:]])
        out = []
        for c in constraints:
            if not isinstance(c, PointConstraint):
                continue
            if self.options.screen:
                need, rows = c.nlp_screen(lo, hi, b_hi, piece)
            else:
                need, rows = np.ones(len(piece), dtype=bool), (True,) * len(c.nlp_bounds(piece[:1]))
            if np.any(need) and any(rows):
                out.append(_Layout(c, np.flatnonzero(need), tuple(rows)))
        return out

    def solve(self, grid: Grid, constraints: Sequence[Constraint], b_start: float, b_end: float) -> GridProfile:
        """The time-optimal b at the grid nodes; same inputs and result as :func:`.reachability.solve_fast`.

        ``timing`` holds the ipopt call's wall time and, when the program was
        built by this call, the build time.
        """
        n = grid.n
        boxes = [c for c in constraints if isinstance(c, AccelBox)]
        piece = grid.piece
        pts_piece = np.concatenate([piece, piece])
        n_pieces = len(constraints[0].pieces)

        cap = np.full(n_pieces, np.inf)
        for c in constraints:
            cap = np.minimum(cap, c.b_cap())
        node_cap = np.minimum(np.concatenate([cap[piece], [np.inf]]), np.concatenate([[np.inf], cap[piece]]))
        tol_b = 1e-9 * max(1.0, float(np.max(node_cap)))
        for what, value, limit in (("v_start", b_start, node_cap[0]), ("v_end", b_end, node_cap[-1])):
            if value > limit + tol_b:
                return GridProfile(
                    PlanStatus.INFEASIBLE,
                    f"{what} {np.sqrt(value):.4g} m/s exceeds the highest admissible speed {np.sqrt(limit):.4g} m/s there",
                    node_cap=node_cap,
                )
        a_lo = np.full(n_pieces, -np.inf)
        a_hi = np.full(n_pieces, np.inf)
        for c in boxes:
            lo, hi = c.box()
            a_lo, a_hi = np.maximum(a_lo, lo), np.minimum(a_hi, hi)
        a_lo, a_hi = a_lo[piece], a_hi[piece]
        layouts = self.layouts(grid, constraints, a_lo, a_hi, node_cap)
        known = (n, tuple(lay.key for lay in layouts)) in self._programs
        prog = self.program(n, layouts)
        build_ms = 0.0 if known else prog.build_ms

        lbx_b = np.zeros(n + 1)
        ubx_b = node_cap.copy()
        lbx_b[0] = ubx_b[0] = min(b_start, node_cap[0])
        lbx_b[-1] = ubx_b[-1] = min(b_end, node_cap[-1])
        # The initial guess uses the caps and a gentle acceleration only, not the fast solver.
        mu_min = float(np.min(constraints[0].pieces.mu))
        a_guess = min(float(np.min(np.minimum(-a_lo, a_hi))), 0.5 * mu_min * GRAVITY)
        b0 = rate_limited(np.minimum(0.9 * node_cap, ubx_b), grid.ds, a_guess, lbx_b[0], lbx_b[-1])
        a0 = (b0[1:] - b0[:-1]) / (2.0 * grid.ds)
        a0_pts = np.concatenate([a0, a0])
        b0_pts = np.concatenate([b0[:-1], b0[1:]])
        x0, params = [b0], [grid.ds]
        lbg, ubg = [a_lo], [a_hi]
        lbx, ubx = [lbx_b], [ubx_b]
        # Points held at standstill: the start or end node when its speed is zero.
        pts_node = np.concatenate([np.arange(n), np.arange(1, n + 1)])
        still = ((pts_node == 0) & (lbx_b[0] == 0.0) & (ubx_b[0] == 0.0)) | ((pts_node == n) & (ubx_b[-1] == 0.0))
        # This problem's constraints, in the cached program's layout (same structure, same order).
        for lay in layouts:
            c, idx = lay.constraint, lay.points
            params.append(c.nlp_params(pts_piece[idx], still[idx]).ravel(order="F"))
            if c.n_aux:
                x0.append(c.nlp_aux_guess(a0_pts[idx], b0_pts[idx], pts_piece[idx]).ravel(order="F"))
                lbx.append(np.full(len(idx) * c.n_aux, -np.inf))
                ubx.append(np.full(len(idx) * c.n_aux, np.inf))
            for (lo, hi), keep in zip(c.nlp_bounds(pts_piece[idx]), lay.rows):
                if keep:
                    lbg.append(lo)
                    ubg.append(hi)
        t0 = time.perf_counter()
        sol = prog.solver(
            x0=np.concatenate(x0),
            p=np.concatenate(params),
            lbx=np.concatenate(lbx),
            ubx=np.concatenate(ubx),
            lbg=np.concatenate(lbg),
            ubg=np.concatenate(ubg),
        )
        solve_ms = 1e3 * (time.perf_counter() - t0)
        stats = prog.solver.stats()
        iterations = {"ipopt": int(stats.get("iter_count", 0))}
        timing = {"solve_ms": solve_ms, "build_ms": build_ms}
        status_text = str(stats.get("return_status", ""))
        if not stats.get("success", False):
            status = PlanStatus.INFEASIBLE if "Infeasible" in status_text else PlanStatus.FAILED
            return GridProfile(status, f"ipopt: {status_text}", node_cap=node_cap, iterations=iterations, timing=timing)
        b = np.clip(np.asarray(sol["x"]).ravel()[: n + 1], 0.0, node_cap)
        return GridProfile(PlanStatus.OK, "", b, node_cap, iterations, timing)


#: The solver used by :func:`~planmpc.planning.optimal.plan_optimal` (its cache lives for the process).
DEFAULT_SOLVER = ExactSolver()
