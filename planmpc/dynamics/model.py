"""The plant: one parameterised CasADi model of the differential-drive robot with slip.

Built once per process (:func:`plant_model`); every physical quantity enters
through the parameter vector ``p`` (:mod:`.params`), so friction, mass, CoG
and yaw inertia can change from one call to the next without rebuilding. The
simulator integrates it (:mod:`.integrator`); the NMPC can reuse the symbolic
pieces (:class:`PlantModel` exposes the expressions and ``casadi.Function``
objects, and :mod:`.tyre` / :mod:`.motor` the sub-models).

Frames and conventions (as ``planmpc.quasistatic``)
---------------------------------------------------
World x/y, heading CCW from world x. Body frame x forward, y left, z up, origin
on the ground below the driven-axle midpoint: the *reference point*, which
follows the path. The states ``u, v`` are the body-frame velocity of the
reference point (not of the CoG): the kinematic model's no-side-slip axle has
``v = 0``, and the CoG's lateral velocity is ``v + r x_g`` (the paper's eq. 7,
``r L_R``). Keeping the states at a fixed body point keeps them continuous
when a load moves the CoG.

Model and assumptions
---------------------
- Rigid body on a flat floor, planar motion (no pitch, roll or heave).
  Newton-Euler in the body frame about the CoG at (x_g, y_g, h):
  ``m a_G = sum F`` and ``I_z dr/dt = sum M_G`` with the CoG acceleration
  ``a_Gx = du/dt - v r - y_g dr/dt - x_g r^2``,
  ``a_Gy = dv/dt + u r + x_g dr/dt - y_g r^2`` (the paper's eqs. 13-15 with
  the sign of u r in eq. 14 corrected, and its eq. 24 generalised: the yaw
  moment is that of every contact force about the CoG).
- Contacts: right wheel (0, -T/2), left wheel (0, +T/2), castor (wheelbase, 0).
  Driven wheels: transient slip and brush forces (:mod:`.tyre`). The castor
  swivels freely and instantly (no swivel dynamics): no horizontal force but
  rolling resistance ``c N_c`` against its contact velocity.
- Normal loads: vertical force balance and the pitch and roll moments about
  the CoG's ground point with the d'Alembert forces of the *current* contact
  forces (load transfer; statically determinate for three contacts). Since
  every contact force is its normal load times a factor that depends only on
  slip (brush model with load-proportional stiffness) or on the castor's
  direction of motion, the loads follow from one 3x3 linear solve: no lag and
  no algebraic loop. A load below zero (a wheel lifting) is outside the
  model; it is clipped smoothly at zero and reported in the outputs unclipped.
- Driven wheels: ``J_w domega/dt = K i - R_t F_x - b omega - c tanh(omega/eps)``
  (motor torque, traction reaction, friction); each wheel has its own
  rotation state, so the wheels can spin or lock. Motor and driver: :mod:`.motor`.
- Wheel angles are states so that encoders can be simulated.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from functools import cache
from typing import Any

import casadi as ca

from ..quasistatic import GRAVITY
from . import motor, tyre
from .params import PARAM_INDEX, PARAM_NAMES

#: Speed (m/s) below which the castor's rolling-resistance direction is blended to zero (as in quasistatic).
CASTOR_SPEED_EPS = 1e-3
#: Width (N) of the smooth clip of negative normal loads.
LOAD_CLIP_EPS = 1e-3


class State(IntEnum):
    """Indices of the state vector (SI units: m, rad, m/s, rad/s, A, -)."""

    X = 0
    Y = 1
    HEADING = 2
    U = 3
    V = 4
    R = 5
    OMEGA_R = 6
    OMEGA_L = 7
    ANGLE_R = 8
    ANGLE_L = 9
    CURRENT_R = 10
    CURRENT_L = 11
    SLIP_XR = 12
    SLIP_YR = 13
    SLIP_XL = 14
    SLIP_YL = 15


class Output(IntEnum):
    """Indices of the output vector.

    SLIP_R, SLIP_L are the true (kinematic) longitudinal slip ratios
    ``(omega R - u_w) / V_ref``, ``V_ref = sqrt(max(|omega R|, |u_w|)^2 + floor^2)``
    (-; 1 spinning on the spot, -1 locked); LAT_SLIP_* the lateral
    slip ``-v_w / V_ref`` (-); USE_* the friction use ``|F| / (mu N)``; FX_*,
    FY_* the body-frame contact forces (N); N_R, N_L, N_C the normal loads
    (N, unclipped); VOLT_* the applied terminal voltages (V); AX, AY the
    body-frame acceleration of the reference point (m/s^2, what an
    accelerometer there reads); R_DOT the yaw acceleration (rad/s^2).
    """

    SLIP_R = 0
    SLIP_L = 1
    LAT_SLIP_R = 2
    LAT_SLIP_L = 3
    USE_R = 4
    USE_L = 5
    FX_R = 6
    FY_R = 7
    FX_L = 8
    FY_L = 9
    N_R = 10
    N_L = 11
    N_C = 12
    VOLT_R = 13
    VOLT_L = 14
    AX = 15
    AY = 16
    R_DOT = 17


STATE_NAMES: tuple[str, ...] = tuple(s.name.lower() for s in State)
OUTPUT_NAMES: tuple[str, ...] = tuple(o.name.lower() for o in Output)
NX, NU, NP, NY = len(State), 2, len(PARAM_NAMES), len(Output)


@dataclass(frozen=True)
class PlantModel:
    """The symbolic plant.

    Attributes
    ----------
    x : states, SX (NX,), see :class:`State`
    u : inputs, SX (2,): commanded motor voltages (V), right then left; the
        model saturates them (supply and current limit) itself
    p : parameters, SX (NP,), in :data:`~planmpc.dynamics.params.PARAM_NAMES` order
    xdot : dx/dt, SX (NX,)
    y : outputs, SX (NY,), see :class:`Output`
    f : ``casadi.Function('plant_f', [x, u, p], [xdot])``
    h : ``casadi.Function('plant_h', [x, u, p], [y])``
    """

    x: Any
    u: Any
    p: Any
    xdot: Any
    y: Any
    f: Any
    h: Any

    state_names: tuple[str, ...] = STATE_NAMES
    output_names: tuple[str, ...] = OUTPUT_NAMES
    param_names: tuple[str, ...] = PARAM_NAMES


def normal_loads(
    f_r: tuple[Any, Any], f_l: tuple[Any, Any], f_c: tuple[Any, Any], mass: Any, cog: tuple[Any, Any, Any], track: Any, wheelbase: Any
) -> tuple[Any, Any, Any]:
    """Normal loads (N) of right wheel, left wheel and castor from the force factors.

    Each contact's horizontal force is its normal load times the factor
    ``(fx, fy)`` (per unit load). Pitch, vertical and roll balance about the
    CoG's ground point, with ``m a_G = sum F``:
    ``wb N_c + h sum F_x = m g x_g``, ``N_r + N_l + N_c = m g``,
    ``(T/2)(N_l - N_r) + h sum F_y = m g y_g``; solved by Cramer's rule.
    """
    xg, yg, h = cog
    half = 0.5 * track
    mg = mass * GRAVITY
    a = [
        [h * f_r[0], h * f_l[0], wheelbase + h * f_c[0]],
        [1.0, 1.0, 1.0],
        [-half + h * f_r[1], half + h * f_l[1], h * f_c[1]],
    ]
    b = [mg * xg, mg, mg * yg]

    def det3(m: list[list[Any]]) -> Any:
        return (
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        )

    det = det3(a)
    out = []
    for col in range(3):
        m = [[b[i] if j == col else a[i][j] for j in range(3)] for i in range(3)]
        out.append(det3(m) / det)
    return out[0], out[1], out[2]


def _clip_load(n: Any) -> Any:
    return 0.5 * (n + ca.sqrt(n * n + LOAD_CLIP_EPS * LOAD_CLIP_EPS))


def build_plant_model(sym: Any = ca.SX) -> PlantModel:
    """Build the symbolic plant (see the module docstring for the equations)."""
    x = sym.sym("x", NX)
    u = sym.sym("u", NU)
    p = sym.sym("p", NP)
    P = {name: p[i] for name, i in PARAM_INDEX.items()}
    psi, vel_u, vel_v, r = x[State.HEADING], x[State.U], x[State.V], x[State.R]
    w = (x[State.OMEGA_R], x[State.OMEGA_L])
    cur = (x[State.CURRENT_R], x[State.CURRENT_L])
    slip = ((x[State.SLIP_XR], x[State.SLIP_YR]), (x[State.SLIP_XL], x[State.SLIP_YL]))
    mu = (P["mu_r"], P["mu_l"])
    rw, half, wb = P["wheel_radius"], 0.5 * P["track"], P["wheelbase"]
    xg, yg, h = P["cog_x"], P["cog_y"], P["cog_z"]
    mass, izz = P["mass"], P["yaw_inertia"]

    # Driven wheels: contact velocities, slip, force per unit load.
    contact_vx = (vel_u + r * half, vel_u - r * half)  # right wheel at y = -T/2, left at +T/2
    slip_dot: list[Any] = []
    per_load: list[Any] = []
    uses: list[Any] = []
    true_slip: list[Any] = []
    lat_slip: list[Any] = []
    for i in range(2):
        rim = rw * w[i]
        v_ref = tyre.reference_speed(rim, contact_vx[i], P["speed_floor"])
        vs_x, vs_y = tyre.slip_velocity(rim, contact_vx[i], vel_v)
        slip_dot.extend(tyre.slip_rate(slip[i][0], slip[i][1], vs_x, vs_y, v_ref, P["relaxation_length"]))
        fx, fy, use = tyre.brush_force_per_load(slip[i][0], slip[i][1], mu[i], P["slip_stiffness"])
        per_load.append((fx, fy))
        uses.append(use)
        true_slip.append(vs_x / v_ref)
        lat_slip.append(vs_y / v_ref)
    # Castor: free swivel, rolling resistance against its contact velocity (u, v + r wb).
    cvx, cvy = vel_u, vel_v + r * wb
    cspeed = ca.sqrt(cvx * cvx + cvy * cvy + CASTOR_SPEED_EPS**2)
    f_c = (-P["castor_rr"] * cvx / cspeed, -P["castor_rr"] * cvy / cspeed)

    n_r, n_l, n_c = normal_loads(per_load[0], per_load[1], f_c, mass, (xg, yg, h), P["track"], wb)
    loads = (_clip_load(n_r), _clip_load(n_l))
    ncp = _clip_load(n_c)
    fx_r, fy_r = loads[0] * per_load[0][0], loads[0] * per_load[0][1]
    fx_l, fy_l = loads[1] * per_load[1][0], loads[1] * per_load[1][1]
    fcx, fcy = ncp * f_c[0], ncp * f_c[1]
    sum_fx = fx_r + fx_l + fcx
    sum_fy = fy_r + fy_l + fcy
    moment = -xg * (fy_r + fy_l) + (half + yg) * fx_r - (half - yg) * fx_l + (wb - xg) * fcy + yg * fcx
    r_dot = moment / izz
    u_dot = sum_fx / mass + vel_v * r + r_dot * yg + r * r * xg
    v_dot = sum_fy / mass - vel_u * r - r_dot * xg + r * r * yg

    # Motors and wheel rotation.
    k = P["motor_constant"]
    volts, cur_dot, w_dot = [], [], []
    for i, fx_i in enumerate((fx_r, fx_l)):
        v_app = motor.applied_voltage(u[i], w[i], k, P["resistance"], P["voltage_max"], P["current_max"])
        volts.append(v_app)
        cur_dot.append(motor.current_rate(v_app, cur[i], w[i], k, P["resistance"], P["inductance"]))
        torque = k * cur[i] - rw * fx_i - motor.friction_torque(w[i], P["viscous_friction"], P["coulomb_friction"])
        w_dot.append(torque / P["wheel_inertia"])

    c, s = ca.cos(psi), ca.sin(psi)
    xdot = ca.vertcat(
        vel_u * c - vel_v * s,
        vel_u * s + vel_v * c,
        r,
        u_dot,
        v_dot,
        r_dot,
        w_dot[0],
        w_dot[1],
        w[0],
        w[1],
        cur_dot[0],
        cur_dot[1],
        *slip_dot,
    )
    y = ca.vertcat(
        true_slip[0],
        true_slip[1],
        lat_slip[0],
        lat_slip[1],
        uses[0],
        uses[1],
        fx_r,
        fy_r,
        fx_l,
        fy_l,
        n_r,
        n_l,
        n_c,
        volts[0],
        volts[1],
        u_dot - vel_v * r,
        v_dot + vel_u * r,
        r_dot,
    )
    f = ca.Function("plant_f", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])
    hfun = ca.Function("plant_h", [x, u, p], [y], ["x", "u", "p"], ["y"])
    return PlantModel(x=x, u=u, p=p, xdot=xdot, y=y, f=f, h=hfun)


@cache
def plant_model() -> PlantModel:
    """The SX plant model, built once per process."""
    return build_plant_model(ca.SX)
