"""The fast time-optimal solver: a backward and a forward reachability pass over the grid, in numpy.

Discrete problem (shared with the exact solver, :mod:`.optimal_exact`)
---------------------------------------------------------------------
Nodes s_0..s_N, squared speeds b_j = v_j^2, one constant acceleration per
interval, a_j = (b_{j+1} - b_j) / (2 ds_j) (b is then linear in s, which is
exactly constant acceleration in time). Constraints: b_j below the speed caps
of both adjacent pieces, and a_j admissible for interval j's piece at *both*
its end nodes, a_j in A_j(b_j) and A_j(b_{j+1}), where A(b) = [lo(b), hi(b)]
is the intersection of every constraint's interval. For the limits that are
convex in (a, b) this makes the whole interval admissible. Time
sum 2 ds_j / (v_j + v_{j+1}) decreases with every b_j, so the optimum is the
largest admissible profile.

Passes
------
Backward: x_N = v_end^2, x_j = min(cap_j, G_j(x_{j+1})), with G_j(y) the
largest b_j from which interval j can land at y braking within the limits:
``x <= y - 2 ds lo(y)`` and ``x + 2 ds lo(x) <= y``. Forward: y_0 = v_start^2,
y_{j+1} = min(x_{j+1}, F_j(y_j)), F_j(x) the largest reachable end:
``y <= x + 2 ds hi(x)`` and ``y - 2 ds hi(y) <= x``. G and F are concave and
increasing (lo is convex, hi concave in b) wherever 2 ds |d(end)/db| < 1; the
friction set's cornering cap (:mod:`.constraints.friction`) keeps the steep
ends at its highest point out of reach, and on coarse grids the greedy choice
near a cap may lose a negligible amount. ``cap_j`` is the highest b with an
admissible acceleration on both pieces at node j.

Each pass is solved for all nodes at once by Newton's method on the
recurrence: linearise every map at the current iterate, solve the linear
recurrence y_{k+1} = min(C_k, p_k y_k + q_k) exactly with a parallel prefix
scan of its maps (compositions of x -> min(C, p x + q) keep that form),
repeat until the step is negligible *and* the pass's exact conditions hold at
the iterate (a vanishing step alone can hide an iterate held at a steep end).
The iterations start from a gentle rate-limited profile, near which the maps
are well conditioned; only the nodes whose b changed are re-evaluated, and a
point constraint is evaluated only on the pieces where it can bind inside the
acceleration boxes and below the caps (the screening of the exact program).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from .constraints import AccelBox, AccelInterval, Constraint, PointConstraint, SpeedCap
from .constraints.base import Side
from .grid import Grid
from .result import PlanStatus

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Newton iterations per pass before giving up.
MAX_NEWTON = 60
#: Convergence: largest change of b between iterations, relative to max(1, max b). Newton's method
#: converges quadratically here, so the iterate after a step this small is accurate far below it; a
#: step alone never ends a pass (see :func:`_newton`).
NEWTON_TOL = 1e-8
#: Accepted violation of an interval condition at the solution (m/s^2).
CHECK_TOL = 1e-7
#: Highest admissible squared speed: bisection rounds and points per round.
_CAP_ROUNDS, _CAP_POINTS = 4, 33
#: Largest slope factor of a linearised map (keeps products of factors finite).
_P_MAX = 2.0

#: Which passes run: ``"auto"`` the compiled ones (:mod:`.passes_c`) where they can, else numpy's;
#: ``"numpy"`` always numpy's (the reference).
Passes = Literal["auto", "numpy"]


@dataclass(frozen=True)
class GridProfile:
    """Result of a grid solver.

    Attributes
    ----------
    status, message : OK, or INFEASIBLE / FAILED and why
    b : squared speeds at the nodes (m^2/s^2), shape (N + 1,) (empty unless OK)
    node_cap : highest admissible b at each node (m^2/s^2), shape (N + 1,)
    iterations : Newton iterations of the backward and forward passes (1 each for the compiled
        passes: one sweep node by node), or solver iterations
    timing : solver-specific times (ms), e.g. the exact solver's program build
    passes : the fast solver's passes that gave the result, ``"numpy"`` or ``"compiled"``
        (``""`` for the exact solver)
    """

    status: PlanStatus
    message: str
    b: FloatArray = field(default_factory=lambda: np.zeros(0))
    node_cap: FloatArray = field(default_factory=lambda: np.zeros(0))
    iterations: dict[str, int] = field(default_factory=dict)
    timing: dict[str, float] = field(default_factory=dict)
    passes: str = ""


class IntervalModel:
    """The intersection of every constraint's admissible accelerations, on a grid.

    Queries are (piece, node) pairs: an interior node of a piece is shared by
    its two intervals; a node between two pieces is queried once per piece.

    Attributes
    ----------
    q_piece, q_node : piece and node of each query, shape (Q,)
    left, right : query of each interval's start and end node, shape (N,)
    """

    def __init__(self, grid: Grid, constraints: Sequence[Constraint]) -> None:
        self.grid = grid
        self.constraints = tuple(constraints)
        self._simple = [c for c in self.constraints if not isinstance(c, PointConstraint)]
        self._points = [c for c in self.constraints if isinstance(c, PointConstraint)]
        # Speed caps and acceleration boxes do not depend on b below their caps: their intersection is
        # the box and the lowest cap, per piece, computed once. Other simple limits are asked each time.
        n_pieces = len(self.constraints[0].pieces)
        zeros, every = np.zeros(n_pieces), np.arange(n_pieces)
        self._box_cap = np.full(n_pieces, np.inf)
        self._accel_box = AccelInterval.unbounded((n_pieces,))
        #: The acceleration bounds per piece of the constraints that do not depend on speed (at b = 0), shape (P,).
        self.box = AccelInterval.unbounded((n_pieces,))
        for c in self._simple:
            if isinstance(c, SpeedCap):
                cap = c.b_cap()
                self._box_cap = np.minimum(self._box_cap, cap)
                # SpeedCap.interval at b = 0, from the cap already computed
                unbounded = AccelInterval.unbounded((n_pieces,))
                none = cap < 0.0
                iv = AccelInterval(np.where(none, np.inf, unbounded.lo), np.where(none, -np.inf, unbounded.hi), zeros, zeros)
            else:
                iv = c.interval(zeros, every)
                if isinstance(c, AccelBox):
                    self._accel_box = self._accel_box.intersect(iv)
            self.box = self.box.intersect(iv)
        self._other_simple = [c for c in self._simple if not isinstance(c, (SpeedCap, AccelBox))]

    @cached_property
    def _queries(self) -> tuple[IntArray, IntArray, IntArray, IntArray]:
        """(left, right, q_node, q_piece), built on first use (the numpy passes' layout; the compiled ones need none)."""
        piece = self.grid.piece
        n = self.grid.n
        change = np.concatenate([[True], piece[1:] != piece[:-1]])
        # Left queries: one per node 0..N-1; a node where the piece changes also gets a right query.
        left = np.arange(n)
        extra = np.flatnonzero(np.concatenate([change[1:], [True]]))  # intervals whose end is a piece change
        right = left + 1
        right[extra] = n + np.arange(len(extra))
        return left, right, np.concatenate([np.arange(n), extra + 1]), np.concatenate([piece, piece[extra]])

    @property
    def left(self) -> IntArray:
        """Query of each interval's start node, shape (N,)."""
        return self._queries[0]

    @property
    def right(self) -> IntArray:
        """Query of each interval's end node, shape (N,)."""
        return self._queries[1]

    @property
    def q_node(self) -> IntArray:
        """Node of each query, shape (Q,)."""
        return self._queries[2]

    @property
    def q_piece(self) -> IntArray:
        """Piece of each query, shape (Q,)."""
        return self._queries[3]

    @property
    def n_queries(self) -> int:
        """Number of queries Q."""
        return len(self.q_node)

    def combined(
        self,
        b: FloatArray,
        piece: IntArray,
        side: Side = "both",
        within: tuple[FloatArray, FloatArray] | None = None,
        near: tuple[FloatArray, FloatArray] | None = None,
    ) -> AccelInterval:
        """Intersection of every constraint's interval at (b, piece) pairs (and of ``within``, if given).

        The caps and boxes go first; each point constraint is told the
        intersection so far, so that it need not locate ends that cannot bind,
        and ``near``, estimates of the ends to start its searches from
        (:meth:`.Constraint.interval`).
        """
        shape = np.shape(b)
        over = np.asarray(b) > self._box_cap[piece]
        box_lo, box_hi = self._accel_box.lo[piece], self._accel_box.hi[piece]
        if within is not None:
            box_lo, box_hi = np.maximum(box_lo, within[0]), np.minimum(box_hi, within[1])
        out = AccelInterval(np.where(over, np.inf, box_lo), np.where(over, -np.inf, box_hi), np.zeros(shape), np.zeros(shape))
        for c in self._other_simple:
            out = out.intersect(c.interval(b, piece, side))
        for c, binds in zip(self._points, self._binds):
            at = binds[piece]
            if np.all(at):
                out = out.intersect(c.interval(b, piece, side, within=(out.lo, out.hi), near=near))
            elif np.any(at):
                i = np.flatnonzero(at)
                near_i = None if near is None else (near[0][i], near[1][i])
                part = c.interval(b[i], piece[i], side, within=(out.lo[i], out.hi[i]), near=near_i)
                full = AccelInterval.unbounded(np.shape(b))
                for name in ("lo", "hi", "dlo", "dhi"):
                    getattr(full, name)[i] = getattr(part, name)
                out = out.intersect(full)
        return out

    @cached_property
    def _binds(self) -> list[NDArray[np.bool_]]:
        """Per point constraint, the pieces where it can bind inside the boxes and below the caps (computed on first use).

        The compiled passes do not need it.

        The screening of the exact program's rows
        (:meth:`~.constraints.PointConstraint.nlp_screen`), applied per piece:
        elsewhere the constraint's interval contains the boxes' and is not
        evaluated.
        """
        n_pieces = len(self.constraints[0].pieces)
        return [c.nlp_screen(self.box.lo, self.box.hi, self._upper, np.arange(n_pieces))[0] for c in self._points]

    @cached_property
    def _upper(self) -> FloatArray:
        """The lowest cap any constraint states on b (m^2/s^2) per piece, shape (P,)."""
        cap = self._box_cap.copy()
        for c in self.constraints:
            if not isinstance(c, SpeedCap):
                cap = np.minimum(cap, c.b_cap())
        return cap

    def piece_caps(self) -> FloatArray:
        """Highest b (m^2/s^2) with an admissible acceleration, per piece, shape (P,).

        Bisection below the smallest cap the constraints state; assumes the
        admissible b on a piece form an interval [0, cap] (true for sets that
        are convex and contain standing still).
        """
        n_pieces = len(self.constraints[0].pieces)
        upper = self._upper.copy()
        pieces = np.arange(n_pieces)
        finite = np.isfinite(upper)
        if not np.all(finite):
            raise ValueError("a piece has no speed cap")  # SpeedLimit always sets one
        # Standing-still-like accelerations first: cheap (ends far from zero need not be located) and
        # enough where the caps leave a = 0 admissible, as the cornering cap does.
        tiny = np.full(n_pieces, 1e-9)
        ok = ~self.combined(upper, pieces, within=(-tiny, tiny)).empty
        rest = np.flatnonzero(~ok)
        if len(rest):
            ok[rest] = ~self.combined(upper[rest], rest).empty
        lo = np.where(ok, upper, 0.0)
        hi = upper.copy()
        todo = np.flatnonzero(~ok)
        for _ in range(_CAP_ROUNDS if len(todo) else 0):
            frac = np.linspace(0.0, 1.0, _CAP_POINTS)[None, :]
            trial = lo[todo, None] + (hi[todo, None] - lo[todo, None]) * frac
            good = ~self.combined(trial.ravel(), np.repeat(todo, _CAP_POINTS)).empty.reshape(trial.shape)
            # The last admissible trial (good is a prefix when the admissible b form an interval).
            k = np.maximum(np.sum(np.cumprod(good, axis=1), axis=1) - 1, 0)
            rows = np.arange(len(todo))
            lo[todo] = trial[rows, k]
            hi[todo] = trial[rows, np.minimum(k + 1, _CAP_POINTS - 1)]
        return lo


def rate_limited(cap: np.ndarray, ds: np.ndarray, accel: float, b_start: float, b_end: float) -> np.ndarray:
    """The largest b <= cap (N + 1,) with |b_{j+1} - b_j| <= 2 accel ds_j and the given ends.

    The two min-plus passes of the heuristic planner at node level (cumulative
    minima); the starting point of the passes' Newton iterations and of the
    exact solver.
    """
    cap = np.array(cap, dtype=float)
    cap[0], cap[-1] = min(cap[0], b_start), min(cap[-1], b_end)
    P = np.concatenate([[0.0], np.cumsum(2.0 * accel * ds)])
    fwd = P + np.minimum.accumulate(cap - P)
    bwd = np.minimum.accumulate((fwd + P)[::-1])[::-1] - P
    out = np.clip(bwd, 0.0, cap)  # the clip only undoes rounding of the prefix sums
    out[0], out[-1] = b_start, b_end
    return out


def min_affine_scan(cap: FloatArray, p: FloatArray, q: FloatArray, y0: float) -> FloatArray:
    """Solve y_{k+1} = min(cap_k, p_k y_k + q_k), k = 0..n-1, from y0; returns y_1..y_n, shape (n,).

    Requires p >= 0. The maps x -> min(C, P x + Q) are closed under
    composition, so a Hillis-Steele prefix scan solves the recurrence in
    log2(n) vectorised rounds.
    """
    C = np.array(cap, dtype=float)
    P = np.array(p, dtype=float)
    Q = np.array(q, dtype=float)
    n = len(C)
    d = 1
    while d < n:
        # Compose map k with map k - d (k - d applied first).
        Cn = np.minimum(C[d:], P[d:] * C[:-d] + Q[d:])
        Qn = P[d:] * Q[:-d] + Q[d:]
        Pn = P[d:] * P[:-d]
        C[d:], P[d:], Q[d:] = Cn, Pn, Qn
        d *= 2
    return np.minimum(C, P * y0 + Q)


class _Evaluator:
    """Caches interval evaluations at the queries; re-evaluates only where b changed.

    A re-evaluation starts the constraints' searches from the cached ends
    extrapolated along their slopes to the new b: between Newton iterations b
    moves little, and a search started that close ends in a step or two.
    """

    def __init__(self, model: IntervalModel, side: Side) -> None:
        self.model = model
        self.side = side
        self.b = np.full(model.n_queries, np.nan)
        self.value: AccelInterval | None = None
        self.evaluations = 0

    def __call__(self, b_nodes: FloatArray) -> AccelInterval:
        """The intervals at the queries for node squared speeds ``b_nodes`` (N + 1,); cached."""
        value, b = self._evaluate(b_nodes)
        self.value, self.b = value, b
        return value

    def check(self, b_nodes: FloatArray, a_min: FloatArray, a_max: FloatArray) -> AccelInterval:
        """The intervals where they matter to accelerations in [a_min, a_max] (Q,); not cached.

        Where b changed, an end that is outside [a_min, a_max] may come back as
        that bound instead of its value (:meth:`IntervalModel.combined` with
        ``within``): enough to tell whether those accelerations are admissible,
        and most such ends need no search.
        """
        return self._evaluate(b_nodes, (a_min, a_max))[0]

    def _evaluate(
        self, b_nodes: FloatArray, within: tuple[FloatArray, FloatArray] | None = None
    ) -> tuple[AccelInterval, FloatArray]:
        m = self.model
        b = np.maximum(b_nodes[m.q_node], 0.0)
        changed = ~(b == self.b)
        self.evaluations += 1
        if self.value is None or np.all(changed):
            return m.combined(b, m.q_piece, self.side, within=within), b
        if not np.any(changed):
            return self.value, b
        i = np.flatnonzero(changed)
        v = self.value
        db = b[i] - self.b[i]
        with np.errstate(invalid="ignore"):
            near = (v.lo[i] + v.dlo[i] * db, v.hi[i] + v.dhi[i] * db)  # nan from infinite ends: no estimate
        part = m.combined(
            b[i], m.q_piece[i], self.side, within=None if within is None else (within[0][i], within[1][i]), near=near
        )
        lo, hi, dlo, dhi = v.lo.copy(), v.hi.copy(), v.dlo.copy(), v.dhi.copy()
        lo[i], hi[i], dlo[i], dhi[i] = part.lo, part.hi, part.dlo, part.dhi
        return AccelInterval(lo, hi, dlo, dhi), b


def _line(p: FloatArray, value: FloatArray, at: FloatArray, reverse: bool = False) -> tuple[FloatArray, FloatArray]:
    """(p, q) of the lines through (at, value) with slopes p clipped to [0, _P_MAX] (reversed if asked)."""
    p = np.clip(p, 0.0, _P_MAX)
    q = value - p * at
    return (p[::-1], q[::-1]) if reverse else (p, q)


def _newton(
    cap_next: FloatArray, y0: float, linearise: Callable[[FloatArray], tuple[FloatArray, FloatArray, float]], start: FloatArray
) -> tuple[FloatArray, int, bool]:
    """Newton iterations on y_{k+1} = min(cap_next_k, H_k(y_k)).

    ``linearise(y)`` gives the maps' lines (p, q) at y and the largest
    violation (m/s^2) of the pass's exact conditions at y. Converged when a
    step is below :data:`NEWTON_TOL` and the conditions hold to
    :data:`CHECK_TOL` / 10: a small step alone can hide an iterate held at a
    steep end of A(b).
    """
    y = start.copy()
    y[0] = y0
    scale = max(1.0, float(np.max(cap_next)))
    step = np.inf
    for it in range(1, MAX_NEWTON + 1):
        p, q, violation = linearise(y)
        if step <= NEWTON_TOL * scale and violation <= 0.1 * CHECK_TOL:
            return y, it - 1, True
        y_new = np.concatenate([[y0], min_affine_scan(cap_next, p, q, y0)])
        step = float(np.max(np.abs(y_new - y)))
        y = y_new
    return y, MAX_NEWTON, False


#: Why a constraint can leave no acceleration even at standstill, for the infeasibility message.
_STANDSTILL_REASON = {
    "friction": "a driven wheel or the castor carries no weight there, or friction cannot hold the robot (check the loads' positions)",
    "current": "the motors' current cannot hold the robot there (check the loads and current_max)",
    "voltage": "the motors' voltage cannot hold the robot there (check the loads and voltage_max)",
}


def standstill_check(constraints: Sequence[Constraint]) -> str:
    """Why some piece admits no acceleration even standing still ("" when every piece does).

    Such a piece has no admissible speed at all, so no profile crosses it;
    the passes would report it as an end speed out of reach, which reads as
    a contradiction ("at most 0 m/s" against a v_start of 0).
    """
    pieces = constraints[0].pieces
    n = len(pieces)
    idx = np.arange(n)
    zero = np.zeros(n)
    for c in constraints:
        empty = c.interval(zero, idx).empty
        if np.any(empty):
            k = int(np.flatnonzero(empty)[0])
            mass = pieces.props[k].mass
            why = _STANDSTILL_REASON.get(c.name, f"the {c.name} limit admits none")
            return (
                f"from s = {pieces.start[k]:.4g} m to {pieces.end[k]:.4g} m ({mass:.4g} kg with the loads on board) "
                f"no acceleration keeps the {c.name} limit, even at standstill: {why}"
            )
    return ""


def solve_fast(grid: Grid, constraints: Sequence[Constraint], b_start: float, b_end: float, passes: Passes = "auto") -> GridProfile:
    """The time-optimal b at the grid nodes by the backward and forward passes.

    Parameters
    ----------
    grid
        The grid (its pieces are the constraints' pieces).
    constraints
        Every limit (:func:`~planmpc.planning.constraints.build_constraints`).
    b_start, b_end
        Squared speeds at the start and the end (m^2/s^2).
    passes
        ``"auto"``: the compiled passes (:mod:`.passes_c`) where they can run, else
        numpy's; ``"numpy"``: numpy's.

    A piece that admits no acceleration even at standstill under some limit
    (:func:`standstill_check`) makes the result INFEASIBLE, with the reason.
    """
    model = IntervalModel(grid, constraints)
    compiled = None
    if passes == "auto":
        from .passes_c import compiled_model

        compiled = compiled_model(model)
    piece_cap = None
    if compiled is not None:
        stuck_at, caps = compiled.prepare()
        if stuck_at == -1:
            piece_cap = caps
        elif stuck_at >= 0:
            compiled = None  # the numpy checks below word the reason
    if piece_cap is None:
        stuck = standstill_check(constraints)
        if stuck:
            return GridProfile(PlanStatus.INFEASIBLE, stuck)
        piece_cap = model.piece_caps()
    cap_int = piece_cap[grid.piece]
    node_cap = np.minimum(np.concatenate([cap_int, [np.inf]]), np.concatenate([[np.inf], cap_int]))
    ds2 = 2.0 * grid.ds
    tol_b = 1e-9 * max(1.0, float(np.max(node_cap)))
    if b_start > node_cap[0] + tol_b:
        return GridProfile(
            PlanStatus.INFEASIBLE,
            f"v_start {np.sqrt(b_start):.4g} m/s exceeds the highest admissible speed {np.sqrt(node_cap[0]):.4g} m/s at the start",
            node_cap=node_cap,
        )
    if b_end > node_cap[-1] + tol_b:
        return GridProfile(
            PlanStatus.INFEASIBLE,
            f"v_end {np.sqrt(b_end):.4g} m/s exceeds the highest admissible speed {np.sqrt(node_cap[-1]):.4g} m/s at the end",
            node_cap=node_cap,
        )
    b_start = min(b_start, float(node_cap[0]))
    b_end = min(b_end, float(node_cap[-1]))
    if compiled is not None:
        done = compiled.passes(node_cap, b_start, b_end)
        if done.status == 0:
            iterations = {"backward": 1, "forward": 1, "evaluations": done.evaluations}
            return GridProfile(PlanStatus.OK, "", done.b, node_cap, iterations, passes="compiled")
    # Newton's method on the passes converges fastest from a profile near the answer: start from
    # a gentle one (linearising at the caps, where the friction ends are steep, stalls it).
    gentle = 0.5 * max(float(np.min(np.minimum(-model.box.lo, model.box.hi))), 1e-3)

    # Backward pass, in reversed node order: z_k = x_{N-k}.
    lower = _Evaluator(model, "lower")

    def lin_backward(z: FloatArray) -> tuple[FloatArray, FloatArray, float]:
        x = z[::-1]
        iv = lower(x)
        lL, sL = iv.lo[model.left], iv.dlo[model.left]
        lR, sR = iv.lo[model.right], iv.dlo[model.right]
        xl, xr = x[:-1], x[1:]
        # x_j <= x_{j+1} - 2 ds lo(x_{j+1}): explicit, linearised at the right node.
        pR = 1.0 - ds2 * sR
        vR = xr - ds2 * lR
        # x_j + 2 ds lo(x_j) <= x_{j+1}: implicit, linearised at the left node (monotone where dL > 0).
        dL = 1.0 + ds2 * sL
        good = dL > 1e-9
        dL = np.where(good, dL, 1.0)
        pL = 1.0 / dL
        vL = np.where(good, (xr - ds2 * (lL - sL * xl)) / dL, np.inf)
        violation = np.maximum(xl + ds2 * lL - xr, xl - xr + ds2 * lR) / ds2
        p, q = _line(np.where(vL < vR, pL, pR), np.minimum(vL, vR), xr, reverse=True)
        return p, q, float(np.max(violation, initial=0.0))

    start = rate_limited(node_cap, grid.ds, gentle, b_start, b_end)
    x_rev, it_b, ok_b = _newton(node_cap[::-1][1:], b_end, lin_backward, start[::-1].copy())
    x = x_rev[::-1]
    if not ok_b or not np.all(np.isfinite(x)):
        return GridProfile(PlanStatus.FAILED, "the backward pass did not converge", node_cap=node_cap)
    if x[0] < b_start - tol_b or np.any(x < -tol_b):
        reach = np.sqrt(max(float(x[0]), 0.0))
        return GridProfile(
            PlanStatus.INFEASIBLE,
            f"v_start {np.sqrt(b_start):.4g} m/s cannot be brought down in time: braking within the limits, at most "
            f"{reach:.4g} m/s at the start keeps every limit ahead and reaches v_end {np.sqrt(b_end):.4g} m/s",
            node_cap=node_cap,
        )
    x = np.maximum(x, 0.0)

    upper = _Evaluator(model, "upper")

    def lin_forward(y: FloatArray) -> tuple[FloatArray, FloatArray, float]:
        iv = upper(y)
        hL, sL = iv.hi[model.left], iv.dhi[model.left]
        hR, sR = iv.hi[model.right], iv.dhi[model.right]
        yl, yr = y[:-1], y[1:]
        # y_{j+1} <= y_j + 2 ds hi(y_j): explicit, linearised at the left node.
        pL = 1.0 + ds2 * sL
        vL = yl + ds2 * hL
        # y_{j+1} - 2 ds hi(y_{j+1}) <= y_j: implicit, linearised at the right node (monotone where dR > 0).
        dR = 1.0 - ds2 * sR
        good = dR > 1e-9
        dR = np.where(good, dR, 1.0)
        pR = 1.0 / dR
        vR = np.where(good, (yl + ds2 * (hR - sR * yr)) / dR, np.inf)
        violation = np.maximum(yr - yl - ds2 * hL, yr - ds2 * hR - yl) / ds2
        p, q = _line(np.where(vR < vL, pR, pL), np.minimum(vL, vR), yl)
        return p, q, float(np.max(violation, initial=0.0))

    y, it_f, ok_f = _newton(x[1:], b_start, lin_forward, rate_limited(x, grid.ds, gentle, b_start, b_end))
    iterations = {"backward": it_b, "forward": it_f, "evaluations": lower.evaluations + upper.evaluations}
    if not ok_f or not np.all(np.isfinite(y)):
        return GridProfile(PlanStatus.FAILED, "the forward pass did not converge", node_cap=node_cap, iterations=iterations)
    if y[-1] < b_end - tol_b:
        return GridProfile(
            PlanStatus.INFEASIBLE,
            f"v_end {np.sqrt(b_end):.4g} m/s cannot be reached: accelerating within the limits the path ends at "
            f"{np.sqrt(max(float(y[-1]), 0.0)):.4g} m/s",
            node_cap=node_cap,
            iterations=iterations,
        )
    y = np.maximum(y, 0.0)
    y[0], y[-1] = b_start, b_end
    # The forward pass ended with its upper conditions met; the lower ones follow from the backward
    # pass, and are checked.
    worst = interval_excess(model, y, lower)
    if worst > CHECK_TOL:
        return GridProfile(
            PlanStatus.FAILED,
            f"the passes ended {worst:.3g} m/s^2 outside the admissible accelerations",
            node_cap=node_cap,
            iterations=iterations,
        )
    return GridProfile(PlanStatus.OK, "", y, node_cap, iterations, passes="numpy")


def interval_excess(model: IntervalModel, b: FloatArray, evaluator: _Evaluator | None = None) -> float:
    """Largest amount (m/s^2) by which an interval's acceleration leaves A(b) at its two end nodes.

    With an ``evaluator`` only its side is checked, reusing its cached
    evaluations; where b changed, only the ends that the accelerations at the
    node could cross are located.
    """
    a = (b[1:] - b[:-1]) / (2.0 * model.grid.ds)
    if evaluator is None:
        iv = model.combined(b[model.q_node], model.q_piece)
    else:
        a_min = np.full(model.n_queries, np.inf)
        a_max = np.full(model.n_queries, -np.inf)
        for q in (model.left, model.right):
            a_min[q] = np.minimum(a_min[q], a)  # a query is the left node of one interval at most, and the right of one
            a_max[q] = np.maximum(a_max[q], a)
        iv = evaluator.check(b, a_min, a_max)
    out = 0.0
    for q in (model.left, model.right):
        out = max(out, float(np.max(np.maximum(iv.lo[q] - a, a - iv.hi[q]))))
    return max(out, 0.0)
