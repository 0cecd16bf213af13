"""Wheel-speed references for the low level: kinematic or slip-compensated, averaged for the encoders.

Kinematic references (the paper's eqs. 5-7 inverted): ``omega = (v +- r T/2) / R``.
They assume rolling without slip. A tyre transmits force only through slip,
and in a turn the lateral force at the driven axle, behind the CoG, makes a
yaw moment ``-x_g F_y`` that the two wheels must balance with a difference of
their traction forces, so with kinematic wheel speeds the robot turns slower
than planned (about 4.5 % at 1.5 m/s on a 0.75 m arc with the default tyre:
understeer), and the heading error that builds up on an arc is never seen
by a low level without position feedback.

Slip-compensated references (:func:`slip_compensated_speeds`): the wheel
speeds that give the planned motion *with* the slip that the planned forces
need, from the controller's own nominal model: the quasi-static forces and
normal loads of :mod:`planmpc.quasistatic` (nominal robot and load, the
floor's nominal mu) and the inverse of the isotropic brush model. The lateral
force is split between the wheels so that both have the same lateral slip
velocity (one rigid axle). The axle then slides sideways at that velocity,
so the heading is led by the sideslip angle ``beta = atan(v_lat / v)``
(yaw rate ``v kappa - dbeta/dt``) for the reference point's *velocity* to
follow the path tangent. Demands beyond the friction limit are capped at
98 % friction use. The sample must be a uniform time grid (dbeta/dt by
finite differences; the sample may repeat its end points, as
``Trajectory.at_time`` clips times to the trajectory). It uses no measurement: it is feedforward, and it is wrong
where the floor or the load differ from the nominal (that is the high
level's job).

Encoder averaging and preview: :func:`wheel_references` (see
:mod:`.low_level`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..body import MassProperties
from ..planning.trajectory import Trajectory, TrajectorySample
from ..quasistatic import body_contact_forces, lateral_share_equal_sideslip, wheel_forces
from ..robot import Robot
from ..tyre_law import rim_speed, slip_for_force

FloatArray = NDArray[np.float64]
SpeedsFn = Callable[[TrajectorySample, float], tuple[FloatArray, FloatArray]]
#: Arc lengths (m) -> mass (kg), CoG (m) and yaw inertia (kg m^2) there, arrays of their shape.
PropsAlong = Callable[[FloatArray], tuple[FloatArray, tuple[FloatArray, FloatArray, FloatArray], FloatArray]]

#: Friction use at which the slip compensation stops growing.
USE_CAP = 0.98
#: Fine sampling of the trajectory for the reference averages, per control period.
FINE_PER_PERIOD = 5


def kinematic_speeds(sample: TrajectorySample, dt: float) -> tuple[FloatArray, FloatArray]:
    """The trajectory's own wheel speeds (rad/s): rolling without slip (``dt`` unused)."""
    return sample.omega_r, sample.omega_l


def brush_slip(fx: ArrayLike, fy: ArrayLike, n: ArrayLike, mu: float, slip_stiffness: float) -> tuple[FloatArray, FloatArray]:
    """Slip (-) that makes the brush model produce force (fx, fy) (N) under load n (N), the use capped at :data:`USE_CAP`.

    :func:`planmpc.tyre_law.slip_for_force`; ``slip_stiffness`` is k, the slip stiffness per unit load.
    """
    return slip_for_force(fx, fy, n, mu, slip_stiffness, USE_CAP)


def slip_compensated_speeds(robot: Robot, props: MassProperties, mu: float, props_along: PropsAlong | None = None) -> SpeedsFn:
    """A function ``speeds(sample, dt)`` from a trajectory sampled every ``dt`` s to the slip-compensated wheel speeds (rad/s).

    Parameters
    ----------
    robot
        The nominal robot (geometry, tyre).
    props
        The mass properties the controller assumes.
    mu
        The floor friction the controller assumes.
    props_along
        Mass, CoG and yaw inertia at arc lengths (``Problem.mass_properties_along``): the loads' schedule
        along the path, read at each sample's planned progress; None: ``props`` everywhere.
    """
    tyre = robot.tyre
    k = tyre.slip_stiffness
    half = 0.5 * robot.track
    rw = robot.wheel_radius
    floor = tyre.speed_floor

    def speeds(sample: TrajectorySample, dt: float) -> tuple[FloatArray, FloatArray]:
        v, a, kappa = sample.v, sample.a, sample.curvature
        if props_along is None:
            f = wheel_forces(robot, props, v, a, kappa)
        else:
            mass, cog, izz = props_along(sample.s)
            f = body_contact_forces(robot, mass, cog, izz, v, v * kappa, a, a * kappa)
        r = v * kappa
        uw = (v + r * half, v - r * half)
        vref = (np.sqrt(uw[0] ** 2 + floor**2), np.sqrt(uw[1] ** 2 + floor**2))
        fy = f.fy
        lam = lateral_share_equal_sideslip(f.fx_r, f.fx_l, fy, f.n_r, f.n_l, vref[0], vref[1], mu, k, USE_CAP)
        sxr, syr = brush_slip(f.fx_r, lam * fy, f.n_r, mu, k)
        sxl, _ = brush_slip(f.fx_l, (1.0 - lam) * fy, f.n_l, mu, k)
        # The axle slides sideways at v_lat = -s_y V_ref: lead the heading by the sideslip angle so that
        # the reference point's velocity, not its heading, follows the path tangent.
        v_lat = -syr * vref[0]
        beta = np.arctan2(v_lat, np.maximum(np.abs(v), floor))
        r = r - np.gradient(beta) / dt if beta.size > 1 else r
        uw = (v + r * half, v - r * half)
        out = []
        for u, sx in zip(uw, (sxr, sxl)):
            out.append(rim_speed(u, sx) / rw)
        return out[0], out[1]

    return speeds


def shaped_references(
    trajectory: Trajectory, period: float, k: NDArray[np.int_], preview: float, speeds: SpeedsFn
) -> tuple[FloatArray, FloatArray]:
    """The window means of :func:`wheel_references` for arbitrary sample indices ``k`` (negative allowed)."""
    width = max(period, preview)
    dt = period / FINE_PER_PERIOD
    centre = k * period - 0.5 * period
    t0 = min(float(centre.min()) - width, 0.0) - period
    t_end = min(float(centre.max()) + period, trajectory.duration + period) + width  # constant afterwards
    n = int(math.ceil((t_end - t0) / dt)) + 2
    t = t0 + dt * np.arange(n)
    sample = trajectory.at_time(t)
    before = t < 0.0
    out = []
    for w in speeds(sample, dt):
        w = np.where(before, 0.0, w)
        angle = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * dt)])
        hi = np.interp(centre + 0.5 * width, t, angle)
        lo = np.interp(centre - 0.5 * width, t, angle)
        out.append((hi - lo) / width)
    return out[0], out[1]


def wheel_references(
    trajectory: Trajectory, period: float, steps: int, preview: float, speeds: SpeedsFn = kinematic_speeds
) -> tuple[FloatArray, FloatArray]:
    """Per-sample references (rad/s) for the encoder readings at ``t_k = k period``, k = 0..steps.

    Returns
    -------
    (right, left)
        Arrays of shape (steps + 1,): the mean of ``speeds(trajectory)`` over
        ``[t_k - T/2 - W/2, t_k - T/2 + W/2]``, ``W = max(period, preview)``.
        Before t = 0 the robot is at rest (reference 0); after the end of the
        trajectory the reference holds its final value. The centred window
        would start moving the wheels W/2 before t = 0; that part of the
        wheel angle (:func:`head_angles`) is not in these samples.
    """
    return shaped_references(trajectory, period, np.arange(steps + 1), preview, speeds)


def head_angles(trajectory: Trajectory, period: float, preview: float, speeds: SpeedsFn = kinematic_speeds) -> tuple[float, float]:
    """Wheel angles (rad) that the centred window puts before the first sample (k < 0).

    The low level starts its wheel-angle error at these values, so that the
    wheels still turn through the trajectory's whole angle (for a start from
    rest at wheel acceleration alpha it is a little below ``alpha W^2 / 48``).
    """
    width = max(period, preview)
    k = np.arange(-int(math.ceil(0.5 * width / period)) - 2, 0)
    right, left = shaped_references(trajectory, period, k, preview, speeds)
    return float(right.sum() * period), float(left.sum() * period)
