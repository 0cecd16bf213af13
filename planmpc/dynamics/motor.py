"""DC motor and driver of one driven wheel, symbolic (CasADi).

Model and assumptions
---------------------
- Permanent-magnet DC motor behind a gearbox of ratio G; everything is
  reflected to the wheel: torque and back-EMF constant ``K = k_t G``
  (N m/A = V s/rad), so the back-EMF is ``K omega`` and the torque ``K i``.
- Armature: ``L di/dt = V_app - R i - K omega`` (the current is a state).
- Driver: the commanded voltage is clipped to the supply ``+-voltage_max``;
  its current limit is ideal and acts on the voltage: the driver keeps the
  terminal voltage within ``[K omega - R i_max, K omega + R i_max]``, so that
  the armature current settles within ``+-current_max`` (with the armature's
  L/R lag, never overshooting it). The supply clip wins where the two
  disagree (back-EMF beyond the supply: regenerative overspeed).
- Friction at the wheel axis: viscous ``b omega`` and Coulomb
  ``c tanh(omega / COULOMB_SPEED)`` (regularised so that it is smooth at rest).
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from .. import motor_law
from ..motor_law import COULOMB_SPEED  # noqa: F401 - re-exported: the plant's users import it from here

Sym = Any


def applied_voltage(command: Sym, omega: Sym, motor_constant: Sym, resistance: Sym, voltage_max: Sym, current_max: Sym) -> Sym:
    """Terminal voltage (V) the driver applies for a commanded voltage (V) at wheel speed omega (rad/s)."""
    lo, hi = motor_law.driver_window(motor_constant, resistance, current_max, voltage_max, omega, ca.fmin, ca.fmax)
    return ca.fmin(ca.fmax(command, lo), hi)


def current_rate(applied: Sym, current: Sym, omega: Sym, motor_constant: Sym, resistance: Sym, inductance: Sym) -> Sym:
    """di/dt (A/s) of the armature."""
    return (applied - resistance * current - motor_constant * omega) / inductance


def friction_torque(omega: Sym, viscous: Sym, coulomb: Sym) -> Sym:
    """Friction torque (N m) at the wheel axis, opposing the rotation."""
    return motor_law.friction_torque(omega, viscous, coulomb, ca.tanh)
