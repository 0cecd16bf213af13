"""The point-mass bound: the clairvoyant problem for a point with the robot's cornering capacity.

A point at the axle midpoint whose velocity points along its heading: states
e (m), chi (rad), v (m/s); controls, constant per interval, the tangential and
normal accelerations a_t, a_n (m/s^2) with

    a_t^2 + a_n^2 <= (c mu g)^2,   |a_t| <= a_max,

c the robot's cornering capacity (:func:`.capacity.cornering_capacity`) with
the interval's mu and loads, at the nominal plan's speed on the interval (the
entry speed on the patch's first interval). Not at the entry speed throughout:
c falls with the speed (the CoG ahead of the axle swings out with r^2 x_g), so
the capacity at the entry speed is short of what the plan uses on slower, tight
dry corners later in the window, and the point could not follow the plan there.
In time ``de/dt = v sin chi``, ``ds/dt = v cos chi / (1 - kappa e)``,
``dchi/dt = a_n / v - kappa ds/dt``, ``dv/dt = a_t``; the window, grid, RK4
along s, start and end conditions and the objective are the robot bound's
(:mod:`.robot_ocp`), without the yaw rate: the point's curvature a_n / v may
jump, so it needs no yaw-rate steps. The constraints depend on the controls
only, so the value converges with the grid (unlike the robot's). Built once
per N.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ..problem import Problem
from ..quasistatic import GRAVITY
from .capacity import cornering_capacity
from .nlp import ProgramCache, ipopt_solver, rk4, solve
from .robot_ocp import CURVATURE_MARGIN
from .window import BoundOptions, EntryState, Window

#: Least speed (m/s) at which the cornering capacity is taken (it falls to 0 with the speed).
CAPACITY_SPEED_MIN = 0.3
#: States (e, chi, v), controls (a_t, a_n), interval parameters (ds, kappa, c mu g), globals (v_min, reg, length).
NX, NC, NPI, NG = 3, 2, 3, 3


def _interval_function() -> ca.Function:
    x0 = ca.SX.sym("x0", NX)
    c = ca.SX.sym("c", NC)
    x1 = ca.SX.sym("x1", NX)
    prm = ca.SX.sym("prm", NPI)
    glob = ca.SX.sym("glob", NG)
    ds, kappa, a_cap = prm[0], prm[1], prm[2]

    def f_s(x: Any) -> Any:
        e, chi, v = x[0], x[1], x[2]
        s_dot = v * ca.cos(chi) / (1.0 - kappa * e)
        return ca.vertcat(v * ca.sin(chi), c[1] / v - kappa * s_dot, c[0]) / s_dot

    defect = x1 - rk4(f_s, x0, ds)
    rows = [(c[0] ** 2 + c[1] ** 2) / a_cap**2]
    for x in (x0, x1):
        margin = 1.0 - kappa * x[0]
        rows += [x[2] * ca.cos(x[1]) - glob[0] * margin, margin]
    reg = (c[0] ** 2 + c[1] ** 2) / GRAVITY**2 * ds / glob[2]
    return ca.Function("pointmass_interval", [x0, c, x1, prm, glob], [defect, ca.vertcat(*rows), reg])


def _build(n: int, options: BoundOptions) -> tuple[Any, int]:
    X = ca.SX.sym("X", NX, n + 1)
    C = ca.SX.sym("C", NC, n)
    eps = ca.SX.sym("eps")
    PRM = ca.SX.sym("prm", NPI, n)
    glob = ca.SX.sym("glob", NG)
    defect, rows, reg = _interval_function().map(n)(X[:, :-1], C, X[:, 1:], PRM, ca.repmat(glob, 1, n))
    e = X[0, :]
    g = ca.vertcat(ca.vec(defect), ca.vec(rows), ca.vec(eps - e), ca.vec(eps + e))
    z = ca.vertcat(ca.vec(X), ca.vec(C), eps)
    p = ca.vertcat(ca.vec(PRM), glob)
    return ipopt_solver("clairvoyant_pointmass", {"x": z, "p": p, "f": eps + glob[1] * ca.sum2(reg), "g": g}, options), n


#: Built programs by (N, ipopt settings).
PROGRAMS = ProgramCache(_build)


def interval_capacity(problem: Problem, win: Window) -> tuple[np.ndarray, dict[str, float]]:
    """c per interval (-), shape (N,): at the plan's speed there (at least :data:`CAPACITY_SPEED_MIN`),
    so that the point can follow the plan wherever the robot can; and c per distinct mu of the window at
    the entry speed (mu as text -> c), for reports."""
    c = np.zeros(win.n)
    table: dict[str, float] = {}
    speed = np.maximum(0.5 * (win.plan_v[:-1] + win.plan_v[1:]), CAPACITY_SPEED_MIN)
    keys = list(zip(win.props, win.mu.tolist()))
    for key in dict.fromkeys(keys):
        props, mu = key
        sel = np.array([k == key for k in keys])
        c[sel] = cornering_capacity(problem.robot, props, speed[sel], mu)
        table.setdefault(f"{mu:g}", float(cornering_capacity(problem.robot, props, max(win.entry_speed, CAPACITY_SPEED_MIN), mu)))
    return c, table


def solve_pointmass(problem: Problem, win: Window, options: BoundOptions, entry: EntryState | None = None) -> dict[str, Any]:
    """Solve the point-mass program on ``win``, from ``entry`` if given (the point moves as the axle midpoint)."""
    n = win.n
    prog, built = PROGRAMS.get((n, options.tol, options.max_iter, options.mu_strategy), n, options)
    cap, table = interval_capacity(problem, win)
    a_cap = cap * win.mu * GRAVITY
    prm = np.column_stack([win.ds, win.kappa, a_cap]).T
    length = float(win.s[-1] - win.s[0])
    p = np.concatenate([prm.ravel(order="F"), [options.v_min, options.regularisation, length]])
    v = win.plan_v
    X0 = np.zeros((NX, n + 1))
    X0[2] = v
    C0 = np.zeros((NC, n))
    C0[0] = win.plan_a
    C0[1] = v[:-1] ** 2 * win.kappa
    box = np.array([10.0, 1.2, 10.0])
    lbX = np.tile(-box[:, None], (1, n + 1))
    ubX = np.tile(box[:, None], (1, n + 1))
    lbX[2] = options.v_min
    lbX[0], ubX[0] = win.offset_box(CURVATURE_MARGIN, box[0])
    v0 = win.entry_speed
    if win.free_start:
        lbX[:, 0] = (-1.0, -0.5, options.v_min)
        ubX[:, 0] = (1.0, 0.5, v0)
    else:
        lbX[:, 0] = ubX[:, 0] = (0.0, 0.0, v0)
    if entry is not None:
        slip = float(np.arctan2(entry.lateral_velocity, entry.speed))
        lbX[:, 0] = ubX[:, 0] = (entry.offset, entry.heading_error + slip, float(np.hypot(entry.speed, entry.lateral_velocity)))
    if options.terminal:
        lbX[:2, n] = ubX[:2, n] = 0.0
        ubX[2, n] = win.plan_v[-1]
    a_max = problem.limits.a_max
    lbC = np.tile(np.array([[-a_max], [-np.inf]]), (1, n))
    ubC = np.tile(np.array([[a_max], [np.inf]]), (1, n))
    lbx = np.concatenate([lbX.ravel(order="F"), lbC.ravel(order="F"), [0.0]])
    ubx = np.concatenate([ubX.ravel(order="F"), ubC.ravel(order="F"), [np.inf]])
    x0 = np.clip(np.concatenate([X0.ravel(order="F"), C0.ravel(order="F"), [0.0]]), lbx, ubx)
    inf = np.inf
    row_lo = np.array([-inf, 0.0, CURVATURE_MARGIN, 0.0, CURVATURE_MARGIN])
    row_hi = np.array([1.0, inf, inf, inf, inf])
    lbg = np.concatenate([np.zeros(NX * n), np.tile(row_lo, n), np.zeros(2 * (n + 1))])
    ubg = np.concatenate([np.zeros(NX * n), np.tile(row_hi, n), np.full(2 * (n + 1), inf)])
    sol = solve(prog, x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    nx = NX * (n + 1)
    X = sol.x[:nx].reshape((NX, n + 1), order="F")
    C = sol.x[nx : nx + NC * n].reshape((NC, n), order="F")
    return {"solution": sol, "X": X, "C": C, "capacity": table, "build_ms": prog.build_ms if built else 0.0, "n": n}
