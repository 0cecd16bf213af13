"""What every controller shares: the interface the simulator calls and command sanitising.

A controller is complete when constructed and has one method,
``step(reading) -> (v_right, v_left)``: motor voltage commands (V) for the
next control period, computed from a :class:`~planmpc.sim.sensors.SensorReading`.
Commands must be finite and within the supply: every controller passes them
through :func:`sanitize_voltage` (and the simulator checks again).
Controllers expose ``telemetry`` (a float array, updated by ``step``) with
``telemetry_names``; the simulator logs it. What else the simulator may ask
(the friction estimate, the NMPC's statistics) :class:`Controller` declares
with defaults; a controller subclasses it and overrides what it has.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from ..motor_law import driver_window
from ..robot import Robot
from .estimator import ImuPoseReading

FloatArray = NDArray[np.float64]


@runtime_checkable
class Controller(Protocol):
    """A controller the simulator can run.

    Subclass it: the members with a body are defaults the subclass inherits.

    Attributes
    ----------
    name : the controller's name (a registry name, e.g. ``"combined"``)
    telemetry : (len(telemetry_names),) float array the controller rewrites each ``step``; the simulator logs it
    """

    name: str
    telemetry: FloatArray

    @property
    def telemetry_names(self) -> tuple[str, ...]: ...

    def step(self, reading: ControllerReading) -> tuple[float, float]:
        """Voltages (V, right then left) for the next control period."""
        ...

    @property
    def finished(self) -> bool:
        """True once the controller has nothing more to do (its reference has ended)."""
        ...

    @property
    def mu_estimate(self) -> float | None:
        """The friction coefficient (-) the controller believes is under the robot; None (the default) if it estimates none."""
        return None

    def mpc_stats(self) -> MpcStats:
        """The NMPC's solve statistics; all zero (the default) for a controller without one."""
        return MpcStats()


class SensorReadingLike(Protocol):
    """The fields of :class:`~planmpc.sim.sensors.SensorReading` the low level needs (read-only)."""

    @property
    def t(self) -> float: ...
    @property
    def omega_r(self) -> float: ...
    @property
    def omega_l(self) -> float: ...


class ControllerReading(SensorReadingLike, ImuPoseReading, Protocol):
    """What the simulator hands a controller each period: encoders, IMU and (sometimes) the pose.

    The low level reads only :class:`SensorReadingLike`'s fields; the high level all of them.
    """


@dataclass(frozen=True)
class MpcStats:
    """Solver statistics of an NMPC controller (all zero for controllers without one).

    Attributes
    ----------
    solves : NMPC solves
    median_ms, p95_ms, max_ms : wall time per solve (ms)
    failures : solves that gave no usable solution
    fallbacks : times the controller fell back to a re-timed plan after repeated failures
    """

    solves: int = 0
    median_ms: float = 0.0
    p95_ms: float = 0.0
    max_ms: float = 0.0
    failures: int = 0
    fallbacks: int = 0


@dataclass(frozen=True)
class DriverLimits:
    """What the controller knows of its motor driver (from the data sheet, i.e. the nominal robot).

    Attributes
    ----------
    voltage_max : supply (V)
    motor_constant : back-EMF constant at the wheel (V s/rad)
    resistance : armature resistance (ohm)
    current_max : driver current limit (A)
    """

    voltage_max: float
    motor_constant: float
    resistance: float
    current_max: float

    @staticmethod
    def of(robot: Robot) -> DriverLimits:
        """The nominal driver of ``robot``."""
        m = robot.motor
        return DriverLimits(m.voltage_max, m.emf_constant_wheel, m.resistance, m.current_max)

    def window(self, omega: float) -> tuple[float, float]:
        """Voltages (V) the driver will actually apply at wheel speed ``omega`` (rad/s): supply and current limit."""
        w = omega if math.isfinite(omega) else 0.0
        return driver_window(self.motor_constant, self.resistance, self.current_max, self.voltage_max, w, min, max)


def sanitize_voltage(v: float, lo: float, hi: float) -> float:
    """``v`` clipped to [lo, hi]; a non-finite ``v`` becomes the admissible value nearest 0."""
    if not math.isfinite(v):
        v = 0.0
    return min(max(v, lo), hi)
