"""The clairvoyant bound on the robot model: one optimal control problem along the path, solved by ipopt.

See :mod:`planmpc.clairvoyant` for what the bound means and why it is one.

Formulation
-----------
Independent variable: the arc length s of the axle midpoint's projection on
the nominal path. States at the grid nodes (Frenet, relative to the path):
lateral offset e (m, + left), heading error chi (rad), body-frame forward
speed u and lateral velocity w of the axle midpoint (m/s), yaw rate r
(rad/s). Controls, constant on each interval: du/dt, dw/dt (m/s^2), dr/dt
(rad/s^2), the right wheel's share beta in [0, 1] of the lateral force (the
split between the wheels is free; splits of opposite sign never help), and a
slip compliance zeta >= 0 at each end of the interval (below). In time,

    de/dt = u sin chi + w cos chi,   ds/dt = (u cos chi - w sin chi) / (1 - kappa e),
    dchi/dt = r - kappa ds/dt,       d(u, w, r)/dt = controls,

and d/ds = (d/dt) / (ds/dt), one RK4 step per interval (kappa, mu and the
mass properties are constant on it). At both ends of every interval: both
driven wheels' friction circles ``fx_i^2 + fy_i^2 <= (mu n_i)^2`` with
``n_i >= 0`` (forces and loads of :func:`planmpc.quasistatic.body_contact_forces`
with the sliding axle: load transfer, the castor without side force and with
its rolling resistance), each motor's current and voltage at the wheels'
rolling speeds (:mod:`planmpc.actuation`'s model, Coulomb friction through
``tanh``), ``ds/dt >= v_min`` and ``1 - kappa e >= 0.1``; ``|du/dt| <= a_max``.
Not ``v_max``, ``omega_max`` or ``alpha_max`` by default: they are the
planners' limits, not physics (``motion_limits`` adds them, and removes the
yaw-rate steps at junctions: the bound of controllers that keep their limits). At the nodes the yaw rate may step (:attr:`.window.Window.steps`):
by ``lambda u (kappa_after - kappa_before)``, lambda in [0, 1], at node 0
over the range the lead-in allows and, with ``yaw_steps``, at every section
junction by at most the path's own step (the planners' model has these
steps; allowing them is a relaxation).

Sideslip (:attr:`.window.BoundOptions.sideslip`)
-----------------------------------------------
``"free"`` (default): w is free and every tyre force anywhere inside its
circle, the widest relaxation of a rigid robot on tyres that never give more
than mu N. It lets the robot skate: sliding sideways with the body yawed
across the path on forces that push along the slide, which no tyre gives, so
the bound is loose, and it falls as the grid is refined.

``"tyre"``: only what isotropic tyres whose force opposes their slip allow
(the brush tyre of :mod:`planmpc.dynamics.tyre` is one), in steady state.
Both driven wheels slide sideways at the axle's w, so their lateral forces
both oppose w and vanish with it: ``w = -zeta fy / (m g)`` with ``zeta >= 0``
(one row per point). Below full sliding a brush tyre of slip stiffness k per
unit load slides sideways no faster than
``V_i |fy_i| / ((k / 3) (n_i - |F_i| / mu))`` with
``V_i = (|u_i| + speed floor) / (1 - 3 mu / k)`` and u_i the wheel's rolling
speed (from the brush law and ``1 - (1 - q)^(1/3) <= q / (1 - q)``); at full
sliding (``|F_i| = mu n_i``) as fast as it likes. The no-slip motion (w = 0,
any split) is always allowed. The relaxation length's lag is left out (3 cm
of rolling for the paper robot). Tighter than ``"free"``, but ipopt needs
several times the iterations.

``"none"``: w = 0, the planners' model. No motion exists when the patch starts
where the plan already needs more friction than the patch has (ice inside a
curve at the dry cornering speed), and it is not a relaxation of a robot that
can slide.

Start (node 0): e = chi = w = 0, u = the plan's speed, r from the lead-in's
range (or an :class:`.window.EntryState`). End: e = chi = w = 0, r = u kappa,
u <= the plan's speed. Objective: eps with ``-eps <= e_k <= eps`` at every
node, plus ``regularisation`` times the controls' mean square in units of g
(the split against an even one), which moves eps by at most that term's value
at the optimum (about 1e-7 m).

The program depends on the robot (geometry, motors, tyres) and the number of
intervals only; everything else is a parameter (the sideslip models differ
in bounds only), so it is built once per (robot, N) and re-solved.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from .. import motor_law, tyre_law
from ..actuation import motor_current, motor_voltage, wheel_torque
from ..problem import Limits
from ..quasistatic import GRAVITY, body_contact_forces
from ..robot import Robot
from .nlp import ProgramCache, ipopt_solver, rk4, solve
from .window import BoundOptions, EntryState, Window

#: States (e, chi, u, w, r); controls (du, dw, dr, beta, zeta_0, zeta_1): beta the right wheel's share of the
#: lateral force, zeta the slip compliance at the interval's start and end (w = -zeta fy / (m g));
#: interval parameters (ds, kappa, mu, m, x_g, y_g, h, I_zz); global parameters (v_min, regularisation, length).
NX, NC, NPI, NG = 5, 6, 8, 3
#: Point rows: friction r/l, normal load r/l, current r/l, voltage r/l, progress, curvature margin,
#: slip compliance (w + zeta fy / (m g) = 0), the tyres' slip bound r/l.
N_POINT_ROWS = 13
#: Least 1 - kappa e (-): the motion stays away from the path's centres of curvature.
CURVATURE_MARGIN = 0.1
#: Boxes on the states and controls, far outside anything the solutions reach; they keep ipopt's steps finite.
STATE_BOX = np.array([10.0, 1.2, 10.0, 5.0, 20.0])
CONTROL_LO = np.array([-np.inf, -50.0, -200.0, 0.0, 0.0, 0.0])  # du is boxed by a_max
CONTROL_HI = np.array([np.inf, 50.0, 200.0, 1.0, 1e3, 1e3])
#: Smoothing (N) of the tyre force magnitude at zero force.
FORCE_EPS = 1e-6


def _robot_key(robot: Robot) -> tuple[Any, ...]:
    """What of the robot enters the program's structure."""
    return (
        robot.track,
        robot.wheelbase,
        robot.wheel_radius,
        robot.wheel_inertia,
        robot.castor_rolling_resistance,
        robot.motor,
        robot.tyre,
    )


def _time_derivative(x: Any, c: Any, kappa: Any) -> tuple[Any, Any]:
    """(dx/dt, ds/dt) of the Frenet model."""
    e, chi, u, w, r = x[0], x[1], x[2], x[3], x[4]
    along = u * ca.cos(chi) - w * ca.sin(chi)
    s_dot = along / (1.0 - kappa * e)
    return ca.vertcat(u * ca.sin(chi) + w * ca.cos(chi), r - kappa * s_dot, c[0], c[1], c[2]), s_dot


def _point_rows(robot: Robot, x: Any, c: Any, zeta: Any, prm: Any, glob: Any) -> tuple[Any, Any]:
    """The rows of one constraint point (see :data:`N_POINT_ROWS`) and its regularisation term."""
    ds, kappa, mu, m, xg, yg, h, izz = (prm[i] for i in range(NPI))
    e, chi, u, w, r = (x[i] for i in range(NX))
    du, dw, dr, beta = (c[i] for i in range(4))
    f = body_contact_forces(robot, m, (xg, yg, h), izz, u, r, du, dr, sqrt=ca.sqrt, maximum=ca.fmax, w=w, w_dot=dw)
    mg = m * GRAVITY
    n0 = 0.5 * mg * (robot.wheelbase - xg) / robot.wheelbase  # one driven wheel's static load: row scale
    half = 0.5 * robot.track
    wheels = (
        (f.fx_r, beta * f.fy, f.n_r, f.omega_r, f.omega_dot_r, beta, u + r * half),
        (f.fx_l, (1.0 - beta) * f.fy, f.n_l, f.omega_l, f.omega_dot_l, 1.0 - beta, u - r * half),
    )
    rows = [(fx**2 + fy**2) / (mu * n0) ** 2 - (n / n0) ** 2 for fx, fy, n, *_ in wheels]
    rows += [n / n0 for _, _, n, *_ in wheels]
    motor = robot.motor
    torques = [motor_law.wheel_torque(robot, fx, om, om_dot, ca.tanh) for fx, _, _, om, om_dot, *_ in wheels]
    rows += [motor_law.armature_current(motor, tau) / motor.current_max for tau in torques]
    rows += [motor_law.terminal_voltage(motor, tau, om) / motor.voltage_max for tau, (_, _, _, om, *_) in zip(torques, wheels)]
    margin = 1.0 - kappa * e
    rows.append(u * ca.cos(chi) - w * ca.sin(chi) - glob[0] * margin)
    rows.append(margin)
    # The tyres (see the module docstring): w = -zeta fy / (m g), zeta >= 0, and below full sliding the
    # lateral slip speed is bounded by the brush model's: (k/3) (n_i - |F_i| / mu) |w| <= V_i |fy_i|.
    rows.append(w + zeta * f.fy / mg)
    tyre = robot.tyre
    inv_theta = tyre_law.saturation_slip(mu, tyre.slip_stiffness)
    for fx, fy, n, _, _, share, rim in wheels:
        v_bound = (ca.sqrt(rim * rim + FORCE_EPS) + tyre.speed_floor) / (1.0 - inv_theta)
        force = ca.sqrt(fx * fx + fy * fy + FORCE_EPS)
        rows.append(tyre_law.theta(mu, tyre.slip_stiffness) * (mu * n - force) * zeta / mg - v_bound * share)
    reg = (du**2 + dw**2 + (dr * half) ** 2) / GRAVITY**2 + 1e-2 * (beta - 0.5) ** 2 + (1e-2 * zeta) ** 2
    return ca.vertcat(*rows), reg


def _interval_function(robot: Robot) -> ca.Function:
    """One interval: defect of the RK4 step, the rows at both ends, the regularisation (weighted by length)."""
    x0 = ca.SX.sym("x0", NX)
    lam = ca.SX.sym("lam")
    c = ca.SX.sym("c", NC)
    x1 = ca.SX.sym("x1", NX)
    prm = ca.SX.sym("prm", NPI)
    step = ca.SX.sym("kappa_step")
    glob = ca.SX.sym("glob", NG)
    ds, kappa = prm[0], prm[1]
    x0p = ca.vertcat(x0[0], x0[1], x0[2], x0[3], x0[4] + lam * x0[2] * step)

    def f_s(x: Any) -> Any:
        xdot, s_dot = _time_derivative(x, c, kappa)
        return xdot / s_dot

    defect = x1 - rk4(f_s, x0p, ds)
    rows0, reg0 = _point_rows(robot, x0p, c, c[4], prm, glob)
    rows1, reg1 = _point_rows(robot, x1, c, c[5], prm, glob)
    reg = 0.5 * (reg0 + reg1) * ds / glob[2]
    return ca.Function("bound_interval", [x0, lam, c, x1, prm, step, glob], [defect, ca.vertcat(rows0, rows1), reg])


def _build(robot: Robot, n: int, options: BoundOptions) -> tuple[Any, int]:
    X = ca.SX.sym("X", NX, n + 1)
    LAM = ca.SX.sym("lam", 1, n + 1)
    C = ca.SX.sym("C", NC, n)
    eps = ca.SX.sym("eps")
    PRM = ca.SX.sym("prm", NPI, n)
    STEP = ca.SX.sym("step", 1, n + 1)
    glob = ca.SX.sym("glob", NG)
    fmap = _interval_function(robot).map(n)
    defect, rows, reg = fmap(X[:, :-1], LAM[:, :-1], C, X[:, 1:], PRM, STEP[:, :-1], ca.repmat(glob, 1, n))
    e = X[0, :]
    kappa_last = PRM[1, n - 1]
    g = ca.vertcat(
        ca.vec(defect),
        ca.vec(rows),
        ca.vec(eps - e),
        ca.vec(eps + e),
        X[4, n] - X[2, n] * kappa_last,
    )
    z = ca.vertcat(ca.vec(X), ca.vec(LAM), ca.vec(C), eps)
    p = ca.vertcat(ca.vec(PRM), ca.vec(STEP), glob)
    f = eps + glob[1] * ca.sum2(reg)
    return ipopt_solver("clairvoyant_robot", {"x": z, "p": p, "f": f, "g": g}, options), n


#: Built programs by (robot, N, ipopt settings).
PROGRAMS = ProgramCache(_build)


def _row_bounds(n: int, options: BoundOptions) -> tuple[np.ndarray, np.ndarray]:
    inf = np.inf
    m = 1.0 if options.motors else inf
    tyre = 0.0 if options.sideslip == "tyre" else inf
    lo_pt = np.array([-inf, -inf, 0.0, 0.0, -m, -m, -m, -m, 0.0, CURVATURE_MARGIN, -tyre, -inf, -inf])
    hi_pt = np.array([0.0, 0.0, inf, inf, m, m, m, m, inf, inf, tyre, tyre, tyre])
    lo = [np.zeros(NX * n), np.tile(np.concatenate([lo_pt, lo_pt]), n), np.zeros(2 * (n + 1))]
    hi = [np.zeros(NX * n), np.tile(np.concatenate([hi_pt, hi_pt]), n), np.full(2 * (n + 1), inf)]
    t = 0.0 if options.terminal else inf
    return np.concatenate([*lo, [-t]]), np.concatenate([*hi, [t]])


def initial_guess(win: Window) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """States (5, N + 1), step fractions (N + 1,) and controls (4, N) that follow the nominal plan."""
    n = win.n
    v = win.plan_v
    k_before = np.concatenate([[win.kappa_before], win.kappa])
    X = np.zeros((NX, n + 1))
    X[2] = v
    X[4] = v * k_before
    lam = win.steps.astype(float)
    if win.kappa_step[0] != 0.0:
        lam[0] = (win.kappa[0] - win.kappa_before) / win.kappa_step[0]
    C = np.zeros((NC, n))
    C[0] = win.plan_a
    C[2] = win.plan_a * win.kappa
    _split_guess(win, X, lam, C)
    return X, lam, C


def _split_guess(win: Window, X: np.ndarray, lam: np.ndarray, C: np.ndarray) -> None:
    """An even lateral split and no slip compliance (in place)."""
    C[3] = 0.5
    C[4:] = 0.0


def solve_robot(
    robot: Robot,
    limits: Limits,
    win: Window,
    options: BoundOptions,
    guess: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    entry: EntryState | None = None,
) -> dict[str, Any]:
    """Solve the robot program on ``win`` from ``guess`` (states, step fractions, controls; by default
    :func:`initial_guess`), starting from ``entry`` if given (else the plan's state): the raw solution
    and the arrays the result needs."""
    n = win.n
    key = (_robot_key(robot), n, options.tol, options.max_iter, options.mu_strategy)
    prog, built = PROGRAMS.get(key, robot, n, options)
    X0, lam0, C0 = guess if guess is not None else initial_guess(win)
    eps0 = float(np.max(np.abs(X0[0])))
    x0 = np.concatenate([X0.ravel(order="F"), lam0, C0.ravel(order="F"), [eps0]])
    prm = np.column_stack([win.ds, win.kappa, win.mu, win.mass]).T
    length = float(win.s[-1] - win.s[0])
    p = np.concatenate([prm.ravel(order="F"), win.kappa_step, [options.v_min, options.regularisation, length]])

    lbX = np.tile(-STATE_BOX[:, None], (1, n + 1))
    ubX = np.tile(STATE_BOX[:, None], (1, n + 1))
    lbX[2] = 0.0
    lbX[0], ubX[0] = win.offset_box(CURVATURE_MARGIN, STATE_BOX[0])
    v0 = win.entry_speed
    if win.free_start:
        lbX[:, 0] = (-1.0, -0.5, options.v_min, -0.5, -5.0)
        ubX[:, 0] = (1.0, 0.5, v0, 0.5, 5.0)
    else:
        lbX[:, 0] = ubX[:, 0] = (0.0, 0.0, v0, 0.0, v0 * win.kappa_before)
    if options.terminal:
        lbX[[0, 1, 3], n] = 0.0
        ubX[[0, 1, 3], n] = 0.0
        ubX[2, n] = win.plan_v[-1]
    ub_lam = win.steps.astype(float)
    if win.free_start:
        ub_lam[0] = 0.0
    if entry is not None:
        lbX[:, 0] = ubX[:, 0] = (entry.offset, entry.heading_error, entry.speed, entry.lateral_velocity, entry.yaw_rate)
        ub_lam[0] = 0.0
    lbC = np.tile(CONTROL_LO[:, None], (1, n))
    ubC = np.tile(CONTROL_HI[:, None], (1, n))
    lbC[0], ubC[0] = -limits.a_max, limits.a_max
    if options.motion_limits:
        lbC[2], ubC[2] = -limits.alpha_max, limits.alpha_max
        lbX[4, 1:], ubX[4, 1:] = -limits.omega_max, limits.omega_max
        ubX[2, 1:] = np.minimum(ubX[2, 1:], limits.v_max)
        ub_lam[1:] = 0.0  # no yaw-rate steps at junctions
    if options.sideslip == "none":
        lbX[3] = ubX[3] = 0.0
        lbC[1] = ubC[1] = 0.0
    if options.sideslip != "tyre":
        ubC[4:] = 0.0
    lbx = np.concatenate([lbX.ravel(order="F"), np.zeros(n + 1), lbC.ravel(order="F"), [0.0]])
    ubx = np.concatenate([ubX.ravel(order="F"), ub_lam, ubC.ravel(order="F"), [np.inf]])
    x0 = np.clip(x0, lbx, ubx)
    lbg, ubg = _row_bounds(n, options)
    sol = solve(prog, x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    nx = NX * (n + 1)
    X = sol.x[:nx].reshape((NX, n + 1), order="F")
    lam = sol.x[nx : nx + n + 1]
    C = sol.x[nx + n + 1 : nx + n + 1 + NC * n].reshape((NC, n), order="F")
    return {"solution": sol, "X": X, "lam": lam, "C": C, "build_ms": prog.build_ms if built else 0.0, "n": n}


def check_point(robot: Robot, win: Window, X: np.ndarray, C: np.ndarray, lam: np.ndarray) -> dict[str, float]:
    """Largest friction use and motor ratio of a solution at both ends of every interval, from the numpy models.

    An evaluation of what the program imposes that does not go through its CasADi rows.
    """
    start = X[:, :-1].copy()
    start[4] += lam[:-1] * start[2] * win.kappa_step[:-1]
    x = np.concatenate([start, X[:, 1:]], axis=1)
    c = np.concatenate([C, C], axis=1)
    mass = np.concatenate([win.mass, win.mass]).T
    mu = np.concatenate([win.mu, win.mu])
    m, xg, yg, h, izz = mass
    _, _, u, w, r = x
    du, dw, dr, beta = c[:4]
    f = body_contact_forces(robot, m, (xg, yg, h), izz, u, r, du, dr, w=w, w_dot=dw)
    fy_r = beta * f.fy
    use = max(
        float(np.max(np.hypot(f.fx_r, fy_r) / (mu * np.maximum(f.n_r, 1e-12)))),
        float(np.max(np.hypot(f.fx_l, f.fy - fy_r) / (mu * np.maximum(f.n_l, 1e-12)))),
    )
    motor = 0.0
    for fx, om, om_dot in ((f.fx_r, f.omega_r, f.omega_dot_r), (f.fx_l, f.omega_l, f.omega_dot_l)):
        tau = wheel_torque(robot, fx, om, om_dot)
        motor = max(
            motor,
            float(np.max(np.abs(motor_current(robot.motor, tau)))) / robot.motor.current_max,
            float(np.max(np.abs(motor_voltage(robot.motor, tau, om)))) / robot.motor.voltage_max,
        )
    return {"friction_use_max": use, "motor_ratio_max": motor}
