"""The kinematic limits: speed, yaw rate, wheel speed, acceleration, yaw acceleration.

All are exact on a grid with constant acceleration per interval: the caps
bound b, which is linear in s on an interval, so they hold between the nodes
when they hold at them; the boxes bound the constant acceleration itself.
"""

from __future__ import annotations

import numpy as np

from .base import AccelBox, DenseState, FloatArray, SpeedCap


def _inverse_abs(x: FloatArray) -> FloatArray:
    """1 / |x|, inf where x = 0."""
    x = np.abs(np.asarray(x, dtype=float))
    # A safe denominator rather than np.errstate, whose context costs more than this arithmetic.
    return np.where(x > 0, 1.0 / np.where(x > 0, x, 1.0), np.inf)


class SpeedLimit(SpeedCap):
    """v <= min(limits.v_max, the section's v_max)."""

    name = "v_max"

    def _cap(self, section: np.ndarray) -> FloatArray:
        given = np.array([np.inf if v is None else v for v in self.problem.section_v_max], dtype=float)
        return np.minimum(self.problem.limits.v_max, given[section])

    def b_cap(self) -> FloatArray:
        return self._cap(self.pieces.section) ** 2

    def usage(self, dense: DenseState) -> FloatArray:
        return dense.v / self._cap(dense.section)


class YawRateLimit(SpeedCap):
    """|omega| = v |kappa| <= omega_max."""

    name = "omega_max"

    def b_cap(self) -> FloatArray:
        return (self.problem.limits.omega_max * _inverse_abs(self.pieces.kappa)) ** 2

    def usage(self, dense: DenseState) -> FloatArray:
        return np.abs(dense.v * dense.kappa) / self.problem.limits.omega_max


class WheelSpeedLimit(SpeedCap):
    """Each driven wheel below the motors' no-load speed: |omega_wheel| <= voltage_max / (k_t G).

    Above that speed the back-EMF alone exceeds the supply voltage, so the
    motor cannot drive the wheel forward (:class:`MotorVoltage` is the
    complete limit; this is the part that depends on speed alone).
    """

    name = "wheel_speed"

    def b_cap(self) -> FloatArray:
        gain = np.maximum(np.abs(self.pieces.wheel_gain[0]), np.abs(self.pieces.wheel_gain[1]))
        return (self.problem.robot.motor.no_load_speed * _inverse_abs(gain)) ** 2

    def usage(self, dense: DenseState) -> FloatArray:
        w = np.maximum(np.abs(dense.forces.omega_r), np.abs(dense.forces.omega_l))
        return w / self.problem.robot.motor.no_load_speed


class AccelerationLimit(AccelBox):
    """|a| <= a_max."""

    name = "a_max"

    def box(self) -> tuple[FloatArray, FloatArray]:
        a = np.full(len(self.pieces), self.problem.limits.a_max)
        return -a, a

    def usage(self, dense: DenseState) -> FloatArray:
        return np.abs(dense.a) / self.problem.limits.a_max


class YawAccelerationLimit(AccelBox):
    """|d(v kappa)/dt| = |a kappa| <= alpha_max inside sections.

    Curvature is constant on a section, so the yaw acceleration there is
    a kappa; the steps of the yaw rate at curvature jumps are not a bounded
    acceleration and are reported separately (``omega_steps``).
    """

    name = "alpha_max"

    def box(self) -> tuple[FloatArray, FloatArray]:
        a = self.problem.limits.alpha_max * _inverse_abs(self.pieces.kappa)
        return -a, a

    def usage(self, dense: DenseState) -> FloatArray:
        return np.abs(dense.a * dense.kappa) / self.problem.limits.alpha_max
