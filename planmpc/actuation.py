"""Wheel torques, motor currents and voltages (numpy), and the check that the motors reach the limits.

The motor law itself is :mod:`planmpc.motor_law` (steady state: torque
``tau = R_t F_x + J_w dw/dt + b w + c sign(w)``, current ``i = tau / (k_t G)``,
voltage ``V = k_t G w + R i``); this module applies it to arrays. Limits:
``|i| <= current_max`` and ``|V| <= voltage_max``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import motor_law
from .body import MassProperties
from .problem import Limits
from .quasistatic import wheel_forces
from .robot import Motor, Robot

FloatArray = NDArray[np.float64]


def wheel_torque(robot: Robot, fx: ArrayLike, omega: ArrayLike, omega_dot: ArrayLike) -> FloatArray:
    """Torque (N m) the motor must deliver at the wheel axis: :func:`planmpc.motor_law.wheel_torque` on arrays.

    Parameters
    ----------
    fx : traction force at the contact (N)
    omega, omega_dot : wheel angular velocity (rad/s) and acceleration (rad/s^2)
    """
    return motor_law.wheel_torque(
        robot, np.asarray(fx, dtype=float), np.asarray(omega, dtype=float), np.asarray(omega_dot, dtype=float)
    )


def motor_current(motor: Motor, torque: ArrayLike) -> FloatArray:
    """Armature current (A) for a wheel-axis torque (N m): :func:`planmpc.motor_law.armature_current` on arrays."""
    return motor_law.armature_current(motor, np.asarray(torque, dtype=float))


def motor_voltage(motor: Motor, torque: ArrayLike, omega: ArrayLike) -> FloatArray:
    """Steady-state terminal voltage (V) at wheel speed (rad/s): :func:`planmpc.motor_law.terminal_voltage` on arrays."""
    return motor_law.terminal_voltage(motor, np.asarray(torque, dtype=float), np.asarray(omega, dtype=float))


@dataclass(frozen=True)
class LimitCheck:
    """Whether the motors reach every motion limit at once.

    Attributes
    ----------
    ok : both ratios are at most 1
    voltage_ratio : largest |V| / voltage_max over the corner cases (-)
    current_ratio : largest |i| / current_max over the corner cases (-)
    worst_case : (v, a, omega, alpha) of the case with the largest ratio
    """

    ok: bool
    voltage_ratio: float
    current_ratio: float
    worst_case: tuple[float, float, float, float]


def limit_check(robot: Robot, limits: Limits, props: MassProperties | None = None) -> LimitCheck:
    """Check the motors at the corners of the limit box.

    The corners: path speed v_max, yaw rate +-omega_max (curvature omega/v),
    path acceleration +-a_max and yaw acceleration +-alpha_max at once. For
    a = +-a_max and alpha = +-alpha_max on a constant-curvature path the yaw
    acceleration would be a kappa; here alpha is imposed independently
    through dkappa/ds, which covers every combination.
    """
    props = props or robot.mass_properties
    v = limits.v_max
    worst = (0.0, (0.0, 0.0, 0.0, 0.0))
    v_ratio = i_ratio = 0.0
    for sw, sa, sal in itertools.product((1.0, -1.0), repeat=3):
        omega = sw * limits.omega_max
        a = sa * limits.a_max
        alpha = sal * limits.alpha_max
        kappa = omega / v
        dkappa = (alpha - a * kappa) / (v * v)
        f = wheel_forces(robot, props, v, a, kappa, dkappa)
        for fx, w, wd in ((f.fx_r, f.omega_r, f.omega_dot_r), (f.fx_l, f.omega_l, f.omega_dot_l)):
            tau = wheel_torque(robot, fx, w, wd)
            vr = float(abs(motor_voltage(robot.motor, tau, w))) / robot.motor.voltage_max
            ir = float(abs(motor_current(robot.motor, tau))) / robot.motor.current_max
            v_ratio, i_ratio = max(v_ratio, vr), max(i_ratio, ir)
            if max(vr, ir) > worst[0]:
                worst = (max(vr, ir), (v, a, omega, alpha))
    return LimitCheck(v_ratio <= 1.0 and i_ratio <= 1.0, v_ratio, i_ratio, worst[1])
