"""The DC motor law of one driven wheel, written once for numpy and CasADi alike.

Everything is reflected to the wheel: torque and back-EMF constant
``K = k_t G`` (N m/A = V s/rad). At wheel speed ``omega`` (rad/s) and wheel
acceleration ``omega_dot`` (rad/s^2) the motor must deliver the torque

    tau = R_t F_x + J_w omega_dot + b omega + c tanh(omega / COULOMB_SPEED)

(traction at the contact, reflected inertia, viscous and Coulomb friction at
the wheel axis; the sign of the Coulomb term is blended over
:data:`COULOMB_SPEED` so that it is smooth at rest), drawing the armature
current ``i = tau / K`` at the steady-state terminal voltage
``V = K omega + R i`` (the inductance's transient neglected). The driver
keeps the terminal voltage within ``[K omega - R i_max, K omega + R i_max]``
(so the current settles within ``+-i_max``) and within the supply
``+-V_max``; the supply wins where the two disagree.

Users: the plant (:mod:`planmpc.dynamics.motor`, with the armature's
dynamics), the planners' motor constraints and :mod:`planmpc.actuation`, the
NMPC, the clairvoyant bound and the low level's driver model. Functions take
the array library's ``tanh``, ``fmin`` and ``fmax`` (numpy's by default;
``casadi.tanh``, ``casadi.fmin``, ``casadi.fmax`` for symbols), as
:func:`planmpc.quasistatic.body_contact_forces` does.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .robot import Motor, Robot

#: Speed (rad/s) over which the Coulomb friction's sign is blended.
COULOMB_SPEED = 1e-2

Fn = Callable[..., Any]


def friction_torque(omega: Any, viscous: Any, coulomb: Any, tanh: Fn = np.tanh) -> Any:
    """Friction torque (N m) at the wheel axis, opposing the rotation: ``b omega + c tanh(omega / COULOMB_SPEED)``."""
    return viscous * omega + coulomb * tanh(omega / COULOMB_SPEED)


def wheel_torque(robot: Robot, fx: Any, omega: Any, omega_dot: Any, tanh: Fn = np.tanh) -> Any:
    """Torque (N m) the motor must deliver at the wheel axis for traction ``fx`` (N) at (omega, omega_dot)."""
    m = robot.motor
    return robot.wheel_radius * fx + robot.wheel_inertia * omega_dot + friction_torque(omega, m.viscous_friction, m.coulomb_friction, tanh)


def armature_current(motor: Motor, torque: Any) -> Any:
    """Armature current (A) for a wheel-axis torque (N m)."""
    return torque / motor.emf_constant_wheel


def terminal_voltage(motor: Motor, torque: Any, omega: Any) -> Any:
    """Steady-state terminal voltage (V) for a wheel-axis torque (N m) at wheel speed omega (rad/s)."""
    return motor.emf_constant_wheel * omega + motor.resistance * armature_current(motor, torque)


def driver_window(
    motor_constant: Any, resistance: Any, current_max: Any, voltage_max: Any, omega: Any, fmin: Fn = np.minimum, fmax: Fn = np.maximum
) -> tuple[Any, Any]:
    """(lo, hi): the terminal voltages (V) the driver applies at wheel speed omega (rad/s).

    The current limit's window around the back-EMF, inside the supply; where
    the back-EMF itself is beyond the supply (regenerative overspeed), both
    ends are the supply's nearest value.
    """
    emf = motor_constant * omega
    span = resistance * current_max
    lo = fmin(fmax(emf - span, -voltage_max), voltage_max)
    hi = fmax(fmin(emf + span, voltage_max), -voltage_max)
    return lo, hi
