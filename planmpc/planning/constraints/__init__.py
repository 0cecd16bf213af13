"""The physical limits of the time-optimal profile, one class each (see :mod:`.base` for the interface)."""

from __future__ import annotations

from ...problem import Problem
from ..pieces import Pieces
from .base import AccelBox, AccelInterval, Constraint, DenseState, NlpPoints, PointConstraint, SpeedCap
from .friction import FrictionCircles
from .kinematic import AccelerationLimit, SpeedLimit, WheelSpeedLimit, YawAccelerationLimit, YawRateLimit
from .motor_limits import MotorCurrent, MotorVoltage

#: Every limit, in the order ``violations`` lists them.
CONSTRAINT_TYPES: tuple[type[Constraint], ...] = (
    SpeedLimit,
    YawRateLimit,
    WheelSpeedLimit,
    AccelerationLimit,
    YawAccelerationLimit,
    FrictionCircles,
    MotorCurrent,
    MotorVoltage,
)
#: Their names (the keys of ``violations``).
CONSTRAINT_NAMES: tuple[str, ...] = tuple(c.name for c in CONSTRAINT_TYPES)


def build_constraints(problem: Problem, pieces: Pieces) -> tuple[Constraint, ...]:
    """Every limit of ``problem`` on its ``pieces``."""
    return tuple(c(problem, pieces) for c in CONSTRAINT_TYPES)


__all__ = [
    "AccelBox",
    "AccelInterval",
    "AccelerationLimit",
    "CONSTRAINT_NAMES",
    "CONSTRAINT_TYPES",
    "Constraint",
    "DenseState",
    "FrictionCircles",
    "MotorCurrent",
    "MotorVoltage",
    "NlpPoints",
    "PointConstraint",
    "SpeedCap",
    "SpeedLimit",
    "WheelSpeedLimit",
    "YawAccelerationLimit",
    "YawRateLimit",
    "build_constraints",
]
