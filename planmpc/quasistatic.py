"""Quasi-static wheel forces and normal loads of a robot following a path without slip.

This is the traction model the planners use (the plant in ``planmpc.dynamics``
resolves the same forces dynamically, from slip).

Model and assumptions
---------------------
- The reference point that follows the path is the midpoint of the driven
  axle (the body-frame origin). It has no lateral velocity (no side slip), so
  the heading is the path tangent, the yaw rate is r = v kappa and the yaw
  acceleration is r' = a kappa + v^2 dkappa/ds.
- Rigid body with its CoG at (x_g, y_g, h) in the body frame (x_g is the paper's
  L_R). Body-frame CoG acceleration (rigid-body kinematics, the axle point
  accelerating at (a, v r)):
  ``a_gx = a - r' y_g - r^2 x_g`` and ``a_gy = v r + r' x_g - r^2 y_g``.
- :func:`body_contact_forces` also takes a *sliding* axle: body-frame velocity
  (u, w) of the axle point with w = dw/dt = 0 the case above. Its
  acceleration is then (du/dt - w r, dw/dt + u r), so
  ``a_gx = du/dt - w r - r' y_g - r^2 x_g`` and
  ``a_gy = dw/dt + u r + r' x_g - r^2 y_g``, and the castor's contact moves
  at (u, w + r wheelbase). Every contact law below is unchanged: a rigid body
  whose tyres may slide still has these loads and, for these accelerations,
  these longitudinal forces and this total lateral force (the clairvoyant
  bound, :mod:`planmpc.clairvoyant`, uses it).
- Three contacts on a flat floor: right wheel (0, -T/2), left wheel
  (0, +T/2), castor (wheelbase, 0). Normal loads follow from the vertical force
  balance and the roll and pitch moments of weight and d'Alembert force at the
  CoG height (statically determinate): longitudinal load transfer moves load
  between axle and castor, lateral transfer between the two driven wheels.
- The castor swivels freely: no horizontal force but the optional rolling
  resistance c N_c, opposite to the castor's velocity.
- Newton-Euler in the plane with the yaw moment of the wheel forces about the
  CoG (the paper's eq. 24, (T/2)(F_xr - F_xl) - L_R (F_yr + F_yl) with CCW yaw,
  generalised to y_g != 0). The longitudinal wheel
  forces are then determined; the split of the total lateral force between
  the two wheels is not (rigid axle). At the friction limit both tyres
  saturate, so the traction limit is that *some* split keeps both wheels in
  their friction circles (:func:`friction_use`).

Sharing the lateral force
-------------------------
Where a model needs each wheel's lateral force, it says which of three rules
it takes; all three live here:

- *any split* (:func:`friction_use`, the planners' friction circles, the
  clairvoyant bound): the traction limit, since the best split is available
  to a rigid axle at saturation;
- *by load* (:func:`lateral_share_by_load`): ``F_y,r = F_y N_r / (N_r + N_l)``,
  both tyres at the same fraction of their friction; smooth and cheap, for
  the slip detector's compliance model and the NMPC's regulariser of its
  split variable;
- *equal sideslip* (:func:`lateral_share_equal_sideslip`): the split at
  which both brush tyres slide sideways at the same speed, which is what a
  rigid axle below saturation does; needs the tyre law, for the
  slip-compensated wheel references.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .body import MassProperties
from .robot import Robot
from .tyre_law import slip_for_force

FloatArray = NDArray[np.float64]

#: Gravitational acceleration (m/s^2).
GRAVITY = 9.81
#: Speed (m/s) below which the castor's rolling-resistance direction is blended to zero.
_CASTOR_SPEED_EPS = 1e-3


@dataclass(frozen=True)
class WheelForces:
    """Quasi-static contact forces; every array has the broadcast shape of the inputs (or is a CasADi expression).

    Attributes
    ----------
    fx_r, fx_l : longitudinal traction of the right / left driven wheel (N, body x)
    fy : total lateral force of the two driven wheels (N, body y)
    n_r, n_l, n_c : normal loads of right wheel, left wheel and castor (N)
    omega_r, omega_l : wheel angular velocities (rad/s)
    omega_dot_r, omega_dot_l : wheel angular accelerations (rad/s^2)
    """

    fx_r: Any
    fx_l: Any
    fy: Any
    n_r: Any
    n_l: Any
    n_c: Any
    omega_r: Any
    omega_l: Any
    omega_dot_r: Any
    omega_dot_l: Any


def body_contact_forces(
    robot: Robot,
    mass: Any,
    cog: tuple[Any, Any, Any],
    yaw_inertia: Any,
    v: Any,
    r: Any,
    a: Any,
    r_dot: Any,
    sqrt: Callable[[Any], Any] = np.sqrt,
    maximum: Callable[[Any, Any], Any] = np.maximum,
    *,
    w: Any = 0.0,
    w_dot: Any = 0.0,
) -> WheelForces:
    """Contact forces for body motion (v, r, a, r_dot), numpy or CasADi alike.

    The model of this module with the yaw rate ``r`` (rad/s) and yaw
    acceleration ``r_dot`` (rad/s^2) given directly instead of through the
    path curvature; ``mass``, ``cog`` and ``yaw_inertia`` may be symbolic (the
    NMPC passes them as parameters). ``sqrt`` and ``maximum`` are the array
    library's (``casadi.sqrt`` and ``casadi.fmax`` for symbols).

    ``v`` and ``a`` are the axle point's body-frame forward velocity u (m/s)
    and its time derivative du/dt (m/s^2); ``w`` (m/s) and ``w_dot`` (m/s^2)
    its lateral velocity (+ left) and dw/dt, zero for the no-slip axle (the
    default, which gives the same numbers bit for bit). The wheel speeds are
    the rolling speeds without longitudinal slip, (u +- r T/2) / R_t.
    """
    xg, yg, h = cog
    half = 0.5 * robot.track
    wb = robot.wheelbase
    # w = w_dot = 0 adds exact zeros, so the no-slip case is unchanged to the last bit.
    agx = a - w * r - r_dot * yg - r * r * xg
    agy = v * r + w_dot + r_dot * xg - r * r * yg
    n_c = mass * (GRAVITY * xg - agx * h) / wb
    n_axle = mass * GRAVITY - n_c
    n_diff = 2.0 * mass * (GRAVITY * yg - agy * h) / robot.track  # n_l - n_r
    n_r = 0.5 * (n_axle - n_diff)
    n_l = 0.5 * (n_axle + n_diff)
    # Castor rolling resistance, opposite to the castor contact's velocity (v, w + r wb).
    cvx, cvy = v, r * wb + w
    speed = sqrt(cvx * cvx + cvy * cvy + _CASTOR_SPEED_EPS**2)
    fc = robot.castor_rolling_resistance * maximum(n_c, 0.0)
    fcx, fcy = -fc * cvx / speed, -fc * cvy / speed
    fy = mass * agy - fcy
    total_x = mass * agx - fcx
    # Yaw moment about the CoG: wheel x-forces, wheel lateral forces (at x = 0), castor force.
    moment = yaw_inertia * r_dot + xg * fy - (wb - xg) * fcy - yg * fcx
    fx_r = (moment + (half - yg) * total_x) / robot.track
    fx_l = total_x - fx_r
    rw = robot.wheel_radius
    return WheelForces(
        fx_r=fx_r,
        fx_l=fx_l,
        fy=fy,
        n_r=n_r,
        n_l=n_l,
        n_c=n_c,
        omega_r=(v + r * half) / rw,
        omega_l=(v - r * half) / rw,
        omega_dot_r=(a + r_dot * half) / rw,
        omega_dot_l=(a - r_dot * half) / rw,
    )


def wheel_forces(
    robot: Robot,
    props: MassProperties,
    v: ArrayLike,
    a: ArrayLike,
    kappa: ArrayLike,
    dkappa_ds: ArrayLike = 0.0,
) -> WheelForces:
    """Contact forces needed to follow the path at speed ``v`` and acceleration ``a``.

    Parameters
    ----------
    robot
        Geometry (track, wheelbase, wheel radius, castor rolling resistance).
    props
        Mass properties including carried loads.
    v, a
        Path speed (m/s) and acceleration (m/s^2) of the axle midpoint.
    kappa, dkappa_ds
        Path curvature (1/m) and its derivative along s (1/m^2).
    """
    v = np.asarray(v, dtype=float)
    a = np.asarray(a, dtype=float)
    kappa = np.asarray(kappa, dtype=float)
    dkappa = np.asarray(dkappa_ds, dtype=float)
    return body_contact_forces(
        robot, props.mass, props.cog, props.yaw_inertia, v, v * kappa, a, a * kappa + v * v * dkappa
    )


def lateral_share_by_load(fy: Any, n_r: Any, n_l: Any, maximum: Callable[[Any, Any], Any] = np.maximum, floor: float = 1.0) -> Any:
    """The right wheel's lateral force (N) when ``fy`` (N) is shared in proportion to the normal loads (N).

    ``fy n_r / max(n_r + n_l, floor)``, numpy or CasADi alike (``maximum``:
    ``casadi.fmax`` for symbols); the left wheel carries the rest.
    """
    return fy * n_r / maximum(n_r + n_l, floor)


def lateral_share_equal_sideslip(
    fx_r: FloatArray,
    fx_l: FloatArray,
    fy: FloatArray,
    n_r: FloatArray,
    n_l: FloatArray,
    speed_r: FloatArray,
    speed_l: FloatArray,
    mu: float,
    slip_stiffness: float,
    use_cap: float,
) -> FloatArray:
    """The right wheel's share (-) of ``fy`` at which both brush tyres slide sideways equally fast, numpy.

    Forces and loads in N, the wheels' contact speeds ``speed_r``, ``speed_l``
    (m/s) (the lateral slip velocity is the lateral slip times it), all of one
    shape; tyre friction use capped at ``use_cap`` (:func:`planmpc.tyre_law.slip_for_force`).
    Bisection to 2.4e-4 of the lateral force; 0.5 where there is no lateral force.
    """
    lam = np.full(np.shape(fy), 0.5)
    turning = np.flatnonzero(np.abs(fy) > 1e-9)  # the split matters only where there is a lateral force
    if turning.size:
        fyt, sign = fy[turning], np.where(fy[turning] >= 0, 1.0, -1.0)
        fxr, fxl, nr, nl = fx_r[turning], fx_l[turning], n_r[turning], n_l[turning]
        vr, vl = speed_r[turning], speed_l[turning]
        lo, hi = np.zeros(turning.size), np.ones(turning.size)
        for _ in range(12):
            mid = 0.5 * (lo + hi)
            _, syr = slip_for_force(fxr, mid * fyt, nr, mu, slip_stiffness, use_cap)
            _, syl = slip_for_force(fxl, (1.0 - mid) * fyt, nl, mu, slip_stiffness, use_cap)
            more = sign * (syr * vr - syl * vl) < 0
            lo, hi = np.where(more, mid, lo), np.where(more, hi, mid)
        lam[turning] = 0.5 * (lo + hi)
    return lam


def friction_use(forces: WheelForces, mu: ArrayLike) -> FloatArray:
    """Smallest fraction of the friction coefficient that the demand needs (-).

    The least ``lam`` such that, with friction ``lam * mu``, some split of the
    lateral force keeps both driven wheels in their friction circles:
    ``|fx_i| <= lam mu n_i`` and
    ``|fy| <= sum_i sqrt((lam mu n_i)^2 - fx_i^2)``. Above 1 the wheels slip.
    ``inf`` where a driven wheel has no normal load.
    """
    mu = np.asarray(mu, dtype=float)
    cap_r = mu * forces.n_r
    cap_l = mu * forces.n_l
    shape = np.broadcast(cap_r, cap_l, forces.fx_r, forces.fx_l, forces.fy).shape
    fx_r = np.broadcast_to(np.abs(forces.fx_r), shape)
    fx_l = np.broadcast_to(np.abs(forces.fx_l), shape)
    fy = np.broadcast_to(np.abs(forces.fy), shape)
    cap_r = np.broadcast_to(cap_r, shape)
    cap_l = np.broadcast_to(cap_l, shape)
    lifted = (cap_r <= 0) | (cap_l <= 0)
    cr = np.where(lifted, 1.0, cap_r)
    cl = np.where(lifted, 1.0, cap_l)
    lo = np.maximum(fx_r / cr, fx_l / cl)

    def lateral_room(lam: FloatArray) -> FloatArray:
        return (
            np.sqrt(np.maximum((lam * cr) ** 2 - fx_r**2, 0.0))
            + np.sqrt(np.maximum((lam * cl) ** 2 - fx_l**2, 0.0))
            - fy
        )

    # lateral_room increases with lam; at lam_i >= sqrt(fx_i^2 + fy^2) / cap_i each wheel alone
    # could carry fy, so this bound brackets the root.
    hi = np.maximum(lo, (fx_r + fx_l + fy) / np.minimum(cr, cl)) + 1e-12
    need = lateral_room(lo) < 0
    if not need.any():
        return np.where(lifted, np.inf, lo)
    lam = np.array(lo, dtype=float).reshape(-1)
    i = np.flatnonzero(need)
    flat = [np.reshape(x, -1)[i] for x in (cr, cl, fx_r, fx_l, fy, lo, hi)]
    lam[i] = _lateral_root(*flat)
    return np.where(lifted, np.inf, lam.reshape(shape))


def _lateral_root(
    cr: FloatArray, cl: FloatArray, xr: FloatArray, xl: FloatArray, fy: FloatArray, lo: FloatArray, hi: FloatArray
) -> FloatArray:
    """The root in ``[lo, hi]`` of ``sqrt(l^2 cr^2 - xr^2) + sqrt(l^2 cl^2 - xl^2) = fy`` (1-D arrays).

    Squaring twice gives a quadratic in ``u = l^2``:
    ``-(cr^2 - cl^2)^2 u^2 + (2 C D - 4 (cr^2 xl^2 + cl^2 xr^2)) u + 4 xr^2 xl^2 - C^2 = 0`` with
    ``C = fy^2 + xr^2 + xl^2`` and ``D = cr^2 + cl^2``. Its root (within about 3e-14, relative) is
    polished by one Newton step on the unsquared equation, whose left side is increasing and concave
    in ``l`` on ``[lo, inf)`` (a Newton step lands at or left of the root and climbs to it from
    there): within 5e-16 of 60 bisections on 60 000 random cases. Where the result does not meet the
    equation to rounding (not seen; a guard), bisection on ``[lo, hi]`` decides.
    """
    cr2, cl2, xr2, xl2 = cr * cr, cl * cl, xr * xr, xl * xl
    c = fy * fy + xr2 + xl2
    d = cr2 + cl2
    qa = -((cr2 - cl2) ** 2)
    qb = 2.0 * c * d - 4.0 * (cr2 * xl2 + cl2 * xr2)
    qc = 4.0 * xr2 * xl2 - c * c
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = np.sqrt(np.maximum(qb * qb - 4.0 * qa * qc, 0.0))
        # The smaller root of qa u^2 + qb u + qc (qa <= 0 < qb), written without cancellation; the
        # larger one belongs to fy^2 < A + B (the second squaring's spurious branch).
        u = np.where(qa < 0.0, 2.0 * qc / (-qb - disc), -qc / qb)
        lam = np.clip(np.sqrt(np.maximum(u, 0.0)), lo, hi)
        lam = np.where(np.isfinite(lam), lam, lo)
        ar = np.sqrt(np.maximum(lam * lam * cr2 - xr2, 0.0))
        al = np.sqrt(np.maximum(lam * lam * cl2 - xl2, 0.0))
        step = (ar + al - fy) / (lam * (cr2 / ar + cl2 / al))
        lam = np.clip(np.where(np.isfinite(step), lam - step, lam), lo, hi)
    ar = np.sqrt(np.maximum(lam * lam * cr2 - xr2, 0.0))
    al = np.sqrt(np.maximum(lam * lam * cl2 - xl2, 0.0))
    bad = ~(np.abs(ar + al - fy) <= 1e-12 * (fy + ar + al + lam * (cr + cl)))
    if bad.any():
        lam[bad] = _bisect_lateral_root(cr[bad], cl[bad], xr[bad], xl[bad], fy[bad], lo[bad], hi[bad])
    return lam


def _bisect_lateral_root(
    cr: FloatArray, cl: FloatArray, xr: FloatArray, xl: FloatArray, fy: FloatArray, lo: FloatArray, hi: FloatArray
) -> FloatArray:
    """:func:`_lateral_root` by 60 bisections (the reference and the guard)."""
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        ok = np.sqrt(np.maximum((mid * cr) ** 2 - xr * xr, 0.0)) + np.sqrt(np.maximum((mid * cl) ** 2 - xl * xl, 0.0)) >= fy
        hi = np.where(ok, mid, hi)
        lo = np.where(ok, lo, mid)
    return hi
