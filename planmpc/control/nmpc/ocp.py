"""The NMPC's optimal control problem: path-parametric, built once in CasADi and re-solved with parameters.

Why path-parametric
-------------------
The error that matters is the distance from the path, not from a point that
a clock moves along it. So the prediction is written in the path's own
coordinates (as in model predictive contouring control, Liniger, Domahidi and
Morari 2015): the progress ``s`` along the path is a state, the lateral
offset ``e`` another, and the speed is free under the friction circles; the
velocity plan enters only as a soft preference. When the friction drops, the
cost of leaving the path (``q_e``) outweighs the cost of being slow (``q_v``),
so the optimiser holds the path first and sheds speed with the friction that
is left; and since the curvature ahead is known as a function of ``s``, the
yaw rate starts to ramp before a line-arc junction instead of after it.

Prediction model
----------------
State ``x = (s, e, theta, v, omega, a_prev, alpha_prev)``: progress (m),
lateral offset of the driven-axle midpoint (m, + left), heading (rad,
unwrapped), speed and yaw rate, and the previous stage's accelerations (so
that the input-rate penalty stays within a stage: the QP then has the
stage-wise structure of an optimal control problem, which HPIPM exploits);
input ``u = (a, alpha, eta, slack)``: acceleration (m/s^2), yaw acceleration
(rad/s^2), the right wheel's share of the lateral force ``eta = F_y,r / (m g)``
(a decision, as the planners' and the bound's best split is, but held close to
equal friction use by a strong pull, ``settings.r_split``: the real-time
iteration's linearised friction rows could otherwise be met by an unphysical
split) and the friction rows' slack. With the path heading
``theta_p(s)`` and curvature ``kappa(s)``, the heading error ``chi = theta -
theta_p(s)`` and the tyres' sideslip velocity ``w`` (:func:`sideslip_velocity`)::

    ds/dt = (v cos chi - w sin chi) / (1 - kappa(s) e)
    de/dt = v sin chi + w cos chi
    dtheta/dt = omega,   dv/dt = a,   domega/dt = alpha,   (a_prev, alpha_prev) <- (a, alpha)

integrated by RK4 (``settings.substeps`` steps per stage). The path ahead is
given as parameters: the curvature ``kappa_0`` at the robot's progress ``s_0``
and up to :data:`JUNCTIONS` curvature jumps ``dkappa_j`` at ``s_j``, each
smoothed over :data:`JUNCTION_WIDTH` (a logistic step in ``kappa`` and its
exact integral, a softplus ramp, in ``theta_p``, so the heading error has no
integration error at a junction); beyond the last junction given the path
continues with its last curvature.

Constraints (per stage)
-----------------------
- ``|a| <= a_max``, ``|alpha| <= alpha_max``, ``v_min <= v <= v_max``,
  ``|omega| <= omega_max``;
- each driven wheel's friction circle at ``mu_margin * mu`` (``mu`` per stage,
  from the controller's friction belief): the quasi-static forces of
  :func:`planmpc.quasistatic.body_contact_forces` (load transfer, the castor)
  at (v, omega, a, alpha), the lateral force split by ``eta``, in units of
  friction use squared; softened by one slack per stage (exact L1 plus
  quadratic penalty) so the problem stays feasible when the belief drops below
  what the current motion needs;
- each motor's current and voltage (:mod:`planmpc.motor_law`).

Cost
----
A sum of squared, weighted residuals (so the RTI can use the Gauss-Newton
Hessian) plus the slack's L1 term: lateral offset (quadratic near the path,
linear in ``|e|`` beyond ``settings.offset_scale``: a robot that has slid wide
is pulled back no harder than a few centimetres off would be, so it does not
aim steeply at the path and then stop to pivot onto it, which on a slippery
floor costs seconds), heading error, speed
against the preference ``v_pref`` (the plan's speed, sampled from the robot's
progress on), curvature error ``omega - v kappa(s)``, the inputs against the
plan's accelerations, input rates, and a strong pull of the lateral split
towards equal friction use.

Decision variables are in stage order ``z = (x_0, u_0, x_1, u_1, ..., x_N)``;
the constraints too (stage k's dynamics, then its six nonlinear rows); the
initial state is fixed by the bounds of ``x_0`` (:meth:`Ocp.bounds`). The
parameters are named (:func:`parameter_layout`, a :class:`~.layout.Layout`).
"""

from __future__ import annotations

import functools
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ... import motor_law, tyre_law
from ...problem import Limits
from ...quasistatic import GRAVITY, body_contact_forces, lateral_share_by_load
from ...robot import Robot
from .layout import Layout
from .settings import NmpcSettings

FloatArray = NDArray[np.float64]

NX, NU = 7, 4
#: Nonlinear inequality rows per stage: friction (2 wheels), current (2), voltage (2).
N_NONLINEAR = 6
#: Curvature jumps of the path ahead that the prediction knows.
JUNCTIONS = 6
#: Width (m) over which a curvature jump is smoothed.
JUNCTION_WIDTH = 0.02
#: Width (m) of the smoothed penalty on progress past the stopping point.
END_WIDTH = 0.01
#: Lateral friction use above which the sideslip model stops growing (its inverse diverges at 1).
SIDESLIP_USE_CAP = 0.95
#: State and input names, in order.
STATE_NAMES = ("s", "e", "theta", "v", "omega", "a_prev", "alpha_prev")
INPUT_NAMES = ("a", "alpha", "eta", "slack")


def offset_residual(e: Any, scale: float) -> Any:
    """The lateral offset's residual (m), whose square is ``e^2 / sqrt(1 + (e / scale)^2)``.

    The square (the cost per unit of ``q_e``) is quadratic in ``e`` near the path and grows like
    ``scale |e|`` far from it (see ``NmpcSettings.offset_scale``); the residual is ``e`` itself
    when ``scale <= 0``. Odd, smooth and
    increasing, with slope 1 at 0, so the Gauss-Newton Jacobian keeps its sign. Works on
    floats, numpy arrays and CasADi expressions alike.
    """
    return e if scale <= 0 else e * (1.0 + (e / scale) ** 2) ** -0.25


def parameter_layout(horizon: int) -> Layout:
    """The named blocks of the parameter vector for ``horizon`` stages.

    ``mu`` (N): friction per stage; ``mass`` (5): (m, x_g, y_g, h, I_zz) with
    the loads on board; ``path`` (3): (s_0, theta_p(s_0), kappa_0);
    ``junction_s``, ``junction_dkappa`` (JUNCTIONS each): the curvature jumps
    ahead (m, 1/m); ``v_pref``, ``omega_pref``, ``s_pref`` (N + 1) and
    ``a_pref``, ``alpha_pref`` (N): the preference (the plan at the times it
    would be at); ``lag_weight`` (N + 1): the weight of each stage's progress
    against ``s_pref`` (weak while the plan goes on, strong once it has ended at
    the goal); ``s_end`` (1): where the robot must stop (the path's end, or far
    beyond it when the path ends at speed).
    """
    n = horizon
    return Layout((
        ("mu", n),
        ("mass", 5),
        ("path", 3),
        ("junction_s", JUNCTIONS),
        ("junction_dkappa", JUNCTIONS),
        ("v_pref", n + 1),
        ("omega_pref", n + 1),
        ("s_pref", n + 1),
        ("lag_weight", n + 1),
        ("a_pref", n),
        ("alpha_pref", n),
        ("s_end", 1),
    ))


def _softplus(x: Any) -> Any:
    """log(1 + exp(x)), written so that it neither overflows nor loses precision."""
    return ca.fmax(x, 0.0) + ca.log1p(ca.exp(-ca.fabs(x)))


def path_curvature(s: Any, path: Any, js: Any, jdk: Any) -> Any:
    """The smoothed curvature (1/m) of the path at progress ``s`` (m), from the ``path`` parameters."""
    k = path[2]
    for j in range(JUNCTIONS):
        k = k + jdk[j] * 0.5 * (1.0 + ca.tanh(0.5 * (s - js[j]) / JUNCTION_WIDTH))  # a logistic step, overflow-free
    return k


def path_heading(s: Any, path: Any, js: Any, jdk: Any) -> Any:
    """The path's heading (rad) at progress ``s``: the exact integral of :func:`path_curvature`."""
    s0, h0, k0 = path[0], path[1], path[2]
    h = h0 + k0 * (s - s0)
    for j in range(JUNCTIONS):
        w = JUNCTION_WIDTH
        h = h + jdk[j] * w * (_softplus((s - js[j]) / w) - _softplus((s0 - js[j]) / w))
    return h


def sideslip_velocity(robot: Robot, v: Any, omega: Any, a: Any, alpha: Any, eta: Any, mu: Any, mp: Any) -> Any:
    """Sideways velocity (m/s, + left) of the axle midpoint from the driven tyres' slip.

    On the isotropic brush model (:mod:`planmpc.tyre_law`) a tyre's slip
    vector points along its force, with the magnitude ``slip_for_use(q)`` of
    its *combined* friction use ``q = |F| / (mu N)``; its lateral part,
    ``slip_for_use(q) F_y / |F|``, is the contact's lateral slip, and the axle
    (one rigid axle: both wheels slide sideways together) moves outward at the
    wheels' mean lateral slip times its speed. So braking in a turn makes the
    robot drift more, not only the turn itself: negligible on a grippy floor,
    a few centimetres per second near the limit on ice, enough to carry the
    robot off the path if the prediction ignores it. The lateral split is the
    OCP's ``eta`` (right wheel's lateral force / (m g)); each ``q`` is capped
    smoothly at :data:`SIDESLIP_USE_CAP` (the inverse diverges at 1).
    """
    f = body_contact_forces(robot, mp[0], (mp[1], mp[2], mp[3]), mp[4], v, omega, a, alpha, sqrt=ca.sqrt, maximum=ca.fmax)
    fy_r = eta * mp[0] * GRAVITY
    slips = []
    for fx, fy, n in ((f.fx_r, fy_r, f.n_r), (f.fx_l, f.fy - fy_r, f.n_l)):
        mag = ca.sqrt(fx * fx + fy * fy + 1e-6)
        q = SIDESLIP_USE_CAP * ca.tanh(mag / (mu * ca.fmax(n, 1.0)) / SIDESLIP_USE_CAP)
        slips.append(tyre_law.slip_for_use(q, mu, robot.tyre.slip_stiffness) * fy / mag)
    return -0.5 * (slips[0] + slips[1]) * v


class Ocp:
    """The symbolic OCP and the numbers every solver shares.

    Parameters
    ----------
    robot, limits
        Geometry, motors and motion limits.
    settings
        Horizon, step, weights.

    Attributes
    ----------
    z, p : CasADi symbols of the decision variables (nz,) and parameters (np,)
    layout : the named layout of ``p``
    residuals : weighted residuals r(z, p); the cost is ``0.5 |r|^2 + linear_cost``
    linear_cost : the slacks' L1 penalty (linear in z)
    cost : the whole cost
    g : constraint expression g(z, p), stage by stage: dynamics, then the nonlinear rows
    lbg, ubg : bounds of g, shape (ng,)
    lbz, ubz : simple bounds of z, shape (nz,), without the initial state (see :meth:`bounds`)
    nx, nu, n_nonlinear : sizes per stage
    ix, iu : indices of each stage's states (N + 1, nx) and inputs (N, nu) in z
    islack : indices of the slacks (N,)
    """

    nx, nu, n_nonlinear = NX, NU, N_NONLINEAR

    def __init__(self, robot: Robot, limits: Limits, settings: NmpcSettings) -> None:
        self.robot, self.limits, self.settings = robot, limits, settings
        N = settings.horizon
        self.N = N
        self.layout = parameter_layout(N)
        self.nz = N * (NX + NU) + NX
        self.np = self.layout.size
        z = ca.SX.sym("z", self.nz)
        p = ca.SX.sym("p", self.np)
        self.z, self.p = z, p
        stride = NX + NU
        self.ix = np.array([[k * stride + i for i in range(NX)] for k in range(N + 1)])
        self.iu = np.array([[k * stride + NX + i for i in range(NU)] for k in range(N)])
        self.islack = self.iu[:, 3]
        X = [z[self.ix[k]] for k in range(N + 1)]
        U = [z[self.iu[k]] for k in range(N)]
        P = self.layout.split(p)
        path, js, jdk, mp = P["path"], P["junction_s"], P["junction_dkappa"], P["mass"]
        s = settings

        def kappa_at(x: Any) -> Any:
            return path_curvature(x[0], path, js, jdk)

        def chi_at(x: Any) -> Any:
            return x[2] - path_heading(x[0], path, js, jdk)

        res: list[Any] = []
        lin: Any = 0
        for k in range(N + 1):
            x = X[k]
            if k > 0:
                w = s.terminal_factor if k == N else 1.0
                res += [
                    np.sqrt(w * s.q_e) * offset_residual(x[1], s.offset_scale),
                    np.sqrt(w * s.q_chi) * chi_at(x),
                    np.sqrt(w * s.q_v) * (x[3] - P["v_pref"][k]),
                    np.sqrt(w * s.q_omega) * (x[4] - P["omega_pref"][k]),
                    np.sqrt(w) * P["lag_weight"][k] * (x[0] - P["s_pref"][k]),
                    np.sqrt(w * s.q_end) * END_WIDTH * _softplus((x[0] - P["s_end"][0]) / END_WIDTH),
                ]
            if k == N:
                break
            u = U[k]
            f = body_contact_forces(robot, mp[0], (mp[1], mp[2], mp[3]), mp[4], x[3], x[4], u[0], u[1], sqrt=ca.sqrt, maximum=ca.fmax)
            equal_use = lateral_share_by_load(f.fy, f.n_r, f.n_l, ca.fmax) / (mp[0] * GRAVITY)
            res += [
                np.sqrt(s.r_a) * (u[0] - P["a_pref"][k]),
                np.sqrt(s.r_alpha) * (u[1] - P["alpha_pref"][k]),
                np.sqrt(s.r_da) * (u[0] - x[5]),
                np.sqrt(s.r_dalpha) * (u[1] - x[6]),
                np.sqrt(s.r_split) * (u[2] - equal_use),
                np.sqrt(s.slack_l2) * u[3],
            ]
            lin += s.slack_l1 * u[3]
        self.residuals = ca.vertcat(*res)
        self.linear_cost = lin
        self.cost = 0.5 * ca.sumsqr(self.residuals) + lin

        rows = []
        for k in range(N):
            rows.append(X[k + 1] - self._step(X[k], U[k], P["mu"][k], mp, kappa_at, chi_at))
            rows.append(self.stage_nonlinear(X[k], U[k], P["mu"][k], mp))
        self.g = ca.vertcat(*rows)
        motor = robot.motor
        i_max, v_max = motor.current_max, motor.voltage_max
        stage_lb = np.concatenate([np.zeros(NX), [-np.inf, -np.inf, -i_max, -i_max, -v_max, -v_max]])
        stage_ub = np.concatenate([np.zeros(NX), [0.0, 0.0, i_max, i_max, v_max, v_max]])
        self.lbg, self.ubg = np.tile(stage_lb, N), np.tile(stage_ub, N)
        assert len(self.lbg) == self.g.shape[0] == (NX + N_NONLINEAR) * N
        lbz = np.full(self.nz, -np.inf)
        ubz = np.full(self.nz, np.inf)
        for k in range(1, N + 1):
            lbz[self.ix[k][3]], ubz[self.ix[k][3]] = s.v_min, limits.v_max
            lbz[self.ix[k][4]], ubz[self.ix[k][4]] = -limits.omega_max, limits.omega_max
        for k in range(N):
            lbz[self.iu[k]] = (-limits.a_max, -limits.alpha_max, -2.0, 0.0)
            ubz[self.iu[k]] = (limits.a_max, limits.alpha_max, 2.0, np.inf)
        self.lbz, self.ubz = lbz, ubz

    @staticmethod
    def shared(robot: Robot, limits: Limits, settings: NmpcSettings) -> Ocp:
        """The OCP for these arguments, built once per process (see :func:`_shared_ocp`)."""
        return _shared_ocp(robot, limits, settings)

    def bounds(self, x0: FloatArray, v_min: float | None = None) -> tuple[FloatArray, FloatArray]:
        """The simple bounds of z with the initial state fixed at ``x0`` (nx,); ``v_min`` replaces the
        settings' lowest speed on every stage (None: keep it).

        An initial speed or yaw rate outside its bounds (a slide that spun the robot past ``omega_max``, a
        robot still backing up faster than ``v_min``) is brought back at the limits' rates (``a_max``,
        ``alpha_max``): stage k's bound is widened to what the stages can reach from ``x0`` by then. Asked
        to be inside at the first stage, the QP would be infeasible (HPIPM's "minimum step length").
        """
        lbz, ubz = self.lbz.copy(), self.ubz.copy()
        if v_min is not None:
            lbz[self.ix[1:, 3]] = v_min
        ramp = self.settings.dt * np.arange(1, self.settings.horizon + 1)
        for col, rate in ((3, self.limits.a_max), (4, self.limits.alpha_max)):
            idx = self.ix[1:, col]
            lbz[idx] = np.minimum(lbz[idx], x0[col] + rate * ramp)
            ubz[idx] = np.maximum(ubz[idx], x0[col] - rate * ramp)
        lbz[self.ix[0]] = ubz[self.ix[0]] = x0
        return lbz, ubz

    def _step(self, x: Any, u: Any, mu: Any, mp: Any, kappa_at: Any, chi_at: Any) -> Any:
        """The state one stage later: RK4 on the motion, the inputs kept as the next stage's previous ones."""
        settings = self.settings
        robot = self.robot
        sideslip = settings.sideslip

        def f(st: Any) -> Any:
            chi = chi_at(st)
            w = sideslip_velocity(robot, st[3], st[4], u[0], u[1], u[2], mu, mp) if sideslip else 0.0
            c, sn = ca.cos(chi), ca.sin(chi)
            sdot = (st[3] * c - w * sn) / (1.0 - kappa_at(st) * st[1])
            return ca.vertcat(sdot, st[3] * sn + w * c, st[4], u[0], u[1])

        m = x[:5]
        h = settings.dt / settings.substeps
        for _ in range(settings.substeps):
            k1 = f(m)
            k2 = f(m + h / 2 * k1)
            k3 = f(m + h / 2 * k2)
            k4 = f(m + h * k3)
            m = m + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return ca.vertcat(m, u[0], u[1])

    def stage_nonlinear(self, x: Any, u: Any, mu: Any, mp: Any) -> Any:
        """Friction (<= slack, in units of friction use squared), motor current and voltage rows of one stage."""
        robot = self.robot
        m = mp[0]
        f = body_contact_forces(robot, m, (mp[1], mp[2], mp[3]), mp[4], x[3], x[4], u[0], u[1], sqrt=ca.sqrt, maximum=ca.fmax)
        mu_eff = self.settings.mu_margin * mu
        # Rows in units of friction use squared: |F|^2 / (mu N0)^2 - (N / N0)^2 <= slack, with N0 the static
        # load of one driven wheel, so that the QP solver's tolerances are relative to a use of 1.
        n0 = 0.5 * m * GRAVITY * (robot.wheelbase - mp[1]) / robot.wheelbase
        fy_r = u[2] * m * GRAVITY
        slack = u[3]
        rows = [
            (f.fx_r**2 + fy_r**2) / (mu_eff * n0) ** 2 - (f.n_r / n0) ** 2 - slack,
            (f.fx_l**2 + (f.fy - fy_r) ** 2) / (mu_eff * n0) ** 2 - (f.n_l / n0) ** 2 - slack,
        ]
        motor = robot.motor
        currents, voltages = [], []
        for fx, w, wd in ((f.fx_r, f.omega_r, f.omega_dot_r), (f.fx_l, f.omega_l, f.omega_dot_l)):
            tau = motor_law.wheel_torque(robot, fx, w, wd, ca.tanh)
            currents.append(motor_law.armature_current(motor, tau))
            voltages.append(motor_law.terminal_voltage(motor, tau, w))
        return ca.vertcat(*rows, *currents, *voltages)

    # -- helpers shared by the solvers ----------------------------------------
    def unpack(self, z: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """States (N + 1, nx), inputs (N, nu) and slacks (N,) of a solution vector."""
        return z[self.ix], z[self.iu], z[self.islack]

    def pack(self, x: FloatArray, u: FloatArray) -> FloatArray:
        """The solution vector of states (N + 1, nx) and inputs (N, nu)."""
        z = np.zeros(self.nz)
        z[self.ix] = x
        z[self.iu] = u
        return z

    def shifted(self, z: FloatArray, stages: int = 1) -> FloatArray:
        """A solution moved ``stages`` stages ahead (the last state and input repeated)."""
        x, u, _ = self.unpack(z)
        k = stages
        x = np.concatenate([x[k:], np.repeat(x[-1:], k, axis=0)])
        u = np.concatenate([u[k:], np.repeat(u[-1:], k, axis=0)])
        return self.pack(x, u)

    def parameters(self, p: FloatArray) -> dict[str, FloatArray]:
        """A numeric parameter vector's blocks by name."""
        return self.layout.split(p)


@functools.lru_cache(maxsize=8)
def _shared_ocp(robot: Robot, limits: Limits, settings: NmpcSettings) -> Ocp:
    """One :class:`Ocp` per (robot, limits, settings) in this process.

    Building the symbolic OCP takes about a second (the path-heading and sideslip expressions of
    every RK4 stage), as long as a short closed-loop run; a sweep worker runs many scenarios of one
    robot. The OCP is read only after construction (solvers copy what they change), so sharing it
    is safe; the arguments are frozen dataclasses, equal when their values are.
    """
    return Ocp(robot, limits, settings)
