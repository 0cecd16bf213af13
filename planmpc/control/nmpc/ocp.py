"""The NMPC's optimal control problem, built once in CasADi and re-solved with parameters.

Prediction model
----------------
The driven-axle midpoint moves as a unicycle whose speed and yaw rate are
driven by acceleration inputs: state ``x = (X, Y, theta, v, omega)`` (m, m,
rad, m/s, rad/s), input ``u = (a, alpha)`` (m/s^2, rad/s^2),
``dx/dt = (v cos theta, v sin theta, omega, a, alpha)``, integrated by one RK4
step per stage. The robot is assumed not to slip sideways at the axle (the
model of :mod:`planmpc.quasistatic`); the constraints keep it in the region
where that holds.

Constraints (per stage)
-----------------------
- |a| <= a_max, |alpha| <= alpha_max, v_min <= v <= v_max, |omega| <= omega_max;
- each driven wheel's friction circle at the friction estimate
  ``mu_margin * mu`` (scaled to friction use squared): the quasi-static forces of :func:`planmpc.quasistatic.
  body_contact_forces` at (v, omega, a, alpha), the lateral force shared in
  proportion to the wheels' normal loads (equal friction use; the planners'
  "best split" is not smooth). Softened by one slack per stage with an exact
  L1 plus a quadratic penalty, so the problem stays feasible when the friction
  estimate drops below what the current motion already needs;
- each motor's current (torque) and steady-state voltage limits.

Cost
----
Quadratic: lateral and longitudinal position error in the reference's frame,
heading, speed and yaw-rate errors, the *curvature* error ``omega - v kappa``
(kappa the path's curvature at the stage's reference: when friction is short
the cheap way out is then to slow down on the curve, not to run wide),
input deviations from the reference's accelerations, input rates, a terminal
weight, the slack penalty.

Decision variables in stage order ``z = (x_0, u_0, s_0, x_1, u_1, s_1, ...,
x_N)``; parameters ``p = (x0, u_prev, mu_0..mu_{N-1}, mass, x_g, y_g, h, I_zz, ref_x,
ref_u, ref_kappa)`` (see :class:`OcpParams`): the friction estimate may differ per stage
(the controller passes its friction map along the predicted path).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ...problem import Limits
from ...quasistatic import GRAVITY, body_contact_forces
from ...robot import Robot
from .settings import NmpcSettings

FloatArray = NDArray[np.float64]

NX, NU, NS = 5, 2, 1
#: Nonlinear inequality rows per stage: friction (2 wheels), current (2), voltage (2).
N_NONLINEAR = 6


@dataclass(frozen=True)
class OcpParams:
    """Numerical parameters of one solve.

    Attributes
    ----------
    x0 : measured state (X, Y, theta, v, omega), shape (5,)
    u_prev : inputs applied in the previous period (a, alpha), shape (2,)
    mu : friction coefficient estimate at each stage (-), shape (N,) (a scalar is broadcast)
    mass : (m, x_g, y_g, h, I_zz) with the loads on board (kg, m, m, m, kg m^2)
    ref_x : reference states, shape (N + 1, 5)
    ref_u : reference inputs, shape (N, 2)
    ref_kappa : path curvature at the reference points (1/m), shape (N + 1,)
    """

    x0: FloatArray
    u_prev: FloatArray
    mu: FloatArray | float
    mass: FloatArray
    ref_x: FloatArray
    ref_u: FloatArray
    ref_kappa: FloatArray

    def vector(self) -> FloatArray:
        """The flat parameter vector ``p``."""
        mu = np.broadcast_to(np.asarray(self.mu, dtype=float), (len(self.ref_u),))
        return np.concatenate(
            [self.x0, self.u_prev, mu, self.mass, self.ref_x.ravel(), self.ref_u.ravel(), self.ref_kappa]
        )


def mass_vector(m: float, cog: tuple[float, float, float], yaw_inertia: float) -> FloatArray:
    """The ``mass`` parameter (m, x_g, y_g, h, I_zz)."""
    return np.array([m, cog[0], cog[1], cog[2], yaw_inertia], dtype=float)


#: Lateral friction use above which the sideslip model stops growing (its inverse diverges at 1).
SIDESLIP_USE_CAP = 0.95


def sideslip_velocity(robot: Robot, x: ca.SX, u: ca.SX, mu: ca.SX, mp: ca.SX) -> ca.SX:
    """Sideways velocity (m/s, +left) of the axle point from the tyres' lateral slip.

    The driven tyres carry the lateral force with a slip angle; on the brush
    model (:mod:`planmpc.dynamics.tyre`) the lateral slip at lateral friction
    use ``q = |F_y| / (mu N_axle)`` is ``(1 - (1 - q)^(1/3)) / theta`` with
    ``theta = k / (3 mu)`` (k the slip stiffness per unit load), and the axle
    point slides outward at that slip times its speed. Negligible on a grippy
    floor, a few centimetres per second near the friction limit on ice: enough
    to carry the robot off the path if the prediction ignores it. ``q`` is
    capped smoothly at :data:`SIDESLIP_USE_CAP`.
    """
    f = body_contact_forces(robot, mp[0], (mp[1], mp[2], mp[3]), mp[4], x[3], x[4], u[0], u[1], sqrt=ca.sqrt, maximum=ca.fmax)
    n_axle = ca.fmax(f.n_r + f.n_l, 1.0)
    use = ca.sqrt(f.fy**2 + 1e-6) / (mu * n_axle)
    q = SIDESLIP_USE_CAP * ca.tanh(use / SIDESLIP_USE_CAP)
    theta = robot.tyre.slip_stiffness / (3.0 * mu)
    slip = (1.0 - (1.0 - q) ** (1.0 / 3.0)) / theta
    return -slip * x[3] * f.fy / ca.sqrt(f.fy**2 + 1e-6)


def rk4(x: ca.SX, u: ca.SX, dt: float, lateral: Callable[[ca.SX], ca.SX] | None = None) -> ca.SX:
    """One RK4 step of the unicycle with acceleration inputs.

    ``lateral(state)`` gives the axle point's sideways velocity (default: none,
    the kinematic unicycle).
    """

    def f(s: ca.SX) -> ca.SX:
        c, sn = ca.cos(s[2]), ca.sin(s[2])
        vl = lateral(s) if lateral is not None else 0.0
        return ca.vertcat(s[3] * c - vl * sn, s[3] * sn + vl * c, s[4], u[0], u[1])

    k1 = f(x)
    k2 = f(x + dt / 2 * k1)
    k3 = f(x + dt / 2 * k2)
    k4 = f(x + dt * k3)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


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
    cost : quadratic cost expression J(z, p)
    g : constraint expression g(z, p): initial state, dynamics, nonlinear rows
    lbg, ubg : bounds of g that do not depend on p, shape (ng,)
    lbz, ubz : simple bounds of z, shape (nz,)
    n_eq : the first n_eq rows of g are equalities
    """

    def __init__(self, robot: Robot, limits: Limits, settings: NmpcSettings) -> None:
        self.robot, self.limits, self.settings = robot, limits, settings
        N = settings.horizon
        self.N = N
        self.nz = N * (NX + NU + NS) + NX
        self.np = NX + NU + N + 5 + (N + 1) * NX + N * NU + (N + 1)
        z = ca.SX.sym("z", self.nz)
        p = ca.SX.sym("p", self.np)
        self.z, self.p = z, p
        stride = NX + NU + NS
        self.ix = np.array([[k * stride + i for i in range(NX)] for k in range(N + 1)])
        self.iu = np.array([[k * stride + NX + i for i in range(NU)] for k in range(N)])
        self.islack = np.array([k * stride + NX + NU for k in range(N)])
        X = [z[self.ix[k]] for k in range(N + 1)]
        U = [z[self.iu[k]] for k in range(N)]
        S = [z[int(self.islack[k])] for k in range(N)]
        x0 = p[0:NX]
        u_prev = p[NX : NX + NU]
        mu = p[NX + NU : NX + NU + N]
        mp = p[NX + NU + N : NX + NU + N + 5]
        o = NX + NU + N + 5
        ref_x = [p[o + k * NX : o + (k + 1) * NX] for k in range(N + 1)]
        o += (N + 1) * NX
        ref_u = [p[o + k * NU : o + (k + 1) * NU] for k in range(N)]
        o += N * NU
        kappa = [p[o + k] for k in range(N + 1)]
        s = settings
        cost = 0
        for k in range(N + 1):
            w = s.terminal_factor if k == N else 1.0
            e = X[k] - ref_x[k]
            c, sn = ca.cos(ref_x[k][2]), ca.sin(ref_x[k][2])
            e_lon = c * e[0] + sn * e[1]
            e_lat = -sn * e[0] + c * e[1]
            e_curv = X[k][4] - X[k][3] * kappa[k]
            cost += w * (
                s.q_lon * e_lon**2 + s.q_lat * e_lat**2 + s.q_heading * e[2] ** 2 + s.q_v * e[3] ** 2
                + s.q_omega * e[4] ** 2 + s.q_curvature * e_curv**2
            )
        for k in range(N):
            du = U[k] - ref_u[k]
            prev = u_prev if k == 0 else U[k - 1]
            rate = U[k] - prev
            cost += s.r_a * du[0] ** 2 + s.r_alpha * du[1] ** 2 + s.r_da * rate[0] ** 2 + s.r_dalpha * rate[1] ** 2
            cost += s.slack_l1 * S[k] + s.slack_l2 * S[k] ** 2
        self.cost = cost

        g_eq = [X[0] - x0]
        for k in range(N):
            lateral = (lambda st, k=k: sideslip_velocity(self.robot, st, U[k], mu[k], mp)) if s.sideslip else None
            g_eq.append(X[k + 1] - rk4(X[k], U[k], s.dt, lateral))
        g_in = [self.stage_nonlinear(X[k], U[k], S[k], mu[k], mp) for k in range(N)]
        self.g = ca.vertcat(*g_eq, *g_in)
        self.n_eq = NX * (N + 1)
        n_in = N_NONLINEAR * N
        motor = robot.motor
        i_max = motor.current_max
        lbg_in = np.tile([-np.inf, -np.inf, -i_max, -i_max, -motor.voltage_max, -motor.voltage_max], N)
        ubg_in = np.tile([0.0, 0.0, i_max, i_max, motor.voltage_max, motor.voltage_max], N)
        self.lbg = np.concatenate([np.zeros(self.n_eq), lbg_in])
        self.ubg = np.concatenate([np.zeros(self.n_eq), ubg_in])
        assert len(self.lbg) == self.g.shape[0] == self.n_eq + n_in
        lbz = np.full(self.nz, -np.inf)
        ubz = np.full(self.nz, np.inf)
        for k in range(1, N + 1):
            lbz[self.ix[k][3]], ubz[self.ix[k][3]] = s.v_min, limits.v_max
            lbz[self.ix[k][4]], ubz[self.ix[k][4]] = -limits.omega_max, limits.omega_max
        for k in range(N):
            lbz[self.iu[k]] = (-limits.a_max, -limits.alpha_max)
            ubz[self.iu[k]] = (limits.a_max, limits.alpha_max)
            lbz[self.islack[k]] = 0.0
        self.lbz, self.ubz = lbz, ubz

    def stage_nonlinear(self, x: ca.SX, u: ca.SX, slack: ca.SX, mu: ca.SX, mp: ca.SX) -> ca.SX:
        """Friction (<= slack, in units of friction use squared), motor current and voltage rows of one stage."""
        robot = self.robot
        m = mp[0]
        f = body_contact_forces(
            robot, m, (mp[1], mp[2], mp[3]), mp[4], x[3], x[4], u[0], u[1], sqrt=ca.sqrt, maximum=ca.fmax
        )
        mu_eff = self.settings.mu_margin * mu
        n_axle = f.n_r + f.n_l
        # Rows in units of friction use squared: |F|^2 / (mu N0)^2 - (N / N0)^2 <= slack, with N0 the
        # static load of one driven wheel, so that OSQP's tolerances are relative to a use of 1.
        n0 = 0.5 * m * GRAVITY * (self.robot.wheelbase - mp[1]) / self.robot.wheelbase
        rows = []
        for fx, n in ((f.fx_r, f.n_r), (f.fx_l, f.n_l)):
            fy = f.fy * n / n_axle
            rows.append((fx**2 + fy**2) / (mu_eff * n0) ** 2 - (n / n0) ** 2 - slack)
        motor = robot.motor
        k_w = motor.emf_constant_wheel
        currents, voltages = [], []
        for fx, w, wd in ((f.fx_r, f.omega_r, f.omega_dot_r), (f.fx_l, f.omega_l, f.omega_dot_l)):
            tau = robot.wheel_radius * fx + robot.wheel_inertia * wd + motor.viscous_friction * w + motor.coulomb_friction * ca.tanh(w / 1e-2)
            i = tau / k_w
            currents.append(i)
            voltages.append(k_w * w + motor.resistance * i)
        return ca.vertcat(*rows, *currents, *voltages)

    # -- helpers shared by the solvers ----------------------------------------
    def unpack(self, z: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """States (N + 1, 5), inputs (N, 2) and slacks (N,) of a solution vector."""
        return z[self.ix], z[self.iu], z[self.islack]

    def pack(self, x: FloatArray, u: FloatArray, slack: FloatArray | None = None) -> FloatArray:
        """The solution vector of states (N + 1, 5), inputs (N, 2) and slacks (N,)."""
        z = np.zeros(self.nz)
        z[self.ix] = x
        z[self.iu] = u
        if slack is not None:
            z[self.islack] = slack
        return z

    def shifted(self, z: FloatArray, dt_shift_stages: int = 1) -> FloatArray:
        """A solution moved ``dt_shift_stages`` stages ahead (the last state / input repeated)."""
        x, u, s = self.unpack(z)
        k = dt_shift_stages
        x = np.concatenate([x[k:], np.repeat(x[-1:], k, axis=0)])
        u = np.concatenate([u[k:], np.repeat(u[-1:], k, axis=0)])
        s = np.concatenate([s[k:], np.repeat(s[-1:], k)])
        return self.pack(x, u, s)

    def initial_guess(self, params: OcpParams) -> FloatArray:
        """A guess from the reference, with the first state at the measurement."""
        x = params.ref_x.copy()
        x[0] = params.x0
        return self.pack(x, params.ref_u)
