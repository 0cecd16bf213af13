"""The paper's "low" mode: wheel-speed references from the planned trajectory, tracked per wheel.

No position feedback: the controller sees only its encoders. Each wheel has
its own speed controller, either the self-tuning pole-placement PID
(:class:`~.adaptive_pid.AdaptiveWheelPid`, ``--controller low``) or the same
PID with gains fixed for the nominal robot (:class:`~.pid.WheelPid`,
``--controller fixed``).

References
----------
The trajectory gives wheel angular velocities ``omega_r(t), omega_l(t)``
(rad/s), kinematic or slip-compensated (:mod:`.reference`). The encoders measure the mean speed of the last control period, so
the reference compared with the reading at ``t_k`` is the mean of the
trajectory's wheel speed over a window centred on ``t_k - T/2``. The window
is ``max(T, preview)`` wide: with ``preview > T`` (default 0.1 s) this
centred moving average also turns the yaw-rate steps at line-arc junctions
(which no motor can follow) into ramps centred on the junction, so the turn
starts as early as it ends late instead of starting late; ramps (constant
acceleration) pass unchanged. The references are computed once, for the whole
run, at construction (the trajectory is known in advance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np
from numpy.typing import NDArray

from ..body import MassProperties
from ..planning.trajectory import Trajectory
from ..robot import Robot
from .adaptive_pid import AdaptationSettings, AdaptiveWheelPid
from .base import Controller, DriverLimits, SensorReadingLike, sanitize_voltage
from .pid import WheelPid
from .reference import PropsAlong, kinematic_speeds, shaped_references, slip_compensated_speeds
from .wheel_model import PoleDesign, WheelModel

FloatArray = NDArray[np.float64]

class LowTelemetry(IntEnum):
    """The low level's telemetry columns (logged by the simulator as ``ctrl_<name>``)."""

    REF_R = 0  # wheel-speed reference, right (rad/s)
    REF_L = 1  # ... left
    GAIN_R = 2  # the wheel model's static gain, right (rad/s per V)
    GAIN_L = 3  # ... left
    B1_R = 4  # the wheel model's input gain b1, right
    B1_L = 5  # ... left


@dataclass(frozen=True)
class LowLevelDesign:
    """Design values of the low-level controller.

    Attributes
    ----------
    poles : closed-loop poles of each wheel-speed loop
    adaptation : estimator settings; None for the fixed-gain PID
    feedforward : add the model-inverse feedforward of the reference
    preview : width (s) of the centred moving average of the wheel-speed references
    slip_compensation : wheel-speed references that include the slip the planned
        forces need (nominal robot, the floor's nominal mu), instead of the
        kinematic (no-slip) ones; see :mod:`.reference`
    model_schedule : fixed gains only: the wheel model, and with it the gains and the
        feedforward, follow the loads' schedule (the model of the robot with the loads on
        board at the planned progress, ``WheelModel.nominal``) instead of staying the empty
        robot's: gain scheduling on known loads, the reference an estimator of the mass
        could at best reach
    """

    poles: PoleDesign = field(default_factory=PoleDesign)
    adaptation: AdaptationSettings | None = field(default_factory=AdaptationSettings)
    feedforward: bool = True
    preview: float = 0.5
    slip_compensation: bool = True
    model_schedule: bool = False


class LowLevelController(Controller):
    """Wheel-speed tracking of a planned trajectory, without position feedback.

    Parameters
    ----------
    robot
        The nominal robot: the controllers' initial (adaptive) or fixed model and the driver limits.
    trajectory
        The planned trajectory (heuristic profile in the paper's low mode).
    period
        Control period (s).
    horizon
        Time (s) up to which references are prepared (the simulation's time limit).
    design
        Poles, adaptation (None: fixed gains), feedforward, preview.
    props
        Mass properties the nominal model is computed for (default: the empty robot).
    props_along
        The loads' schedule along the path (``Problem.mass_properties_along``) for the slip-compensated
        references, read at each reference sample's planned progress (the low level has no position
        feedback: where the plan says the robot is), and for ``design.model_schedule`` at each control
        period's planned progress; None: ``props`` throughout.
    mu
        Floor friction the slip compensation assumes.
    name
        Name reported by the simulator.

    Attributes
    ----------
    telemetry : shape (6,), updated by :meth:`step`: the references (rad/s) and
        the model's static gains (rad/s per V) and input gains b1 of the right
        and left wheel, laid out by :class:`LowTelemetry`
    """

    telemetry_names = tuple(m.name.lower() for m in LowTelemetry)

    def __init__(
        self,
        robot: Robot,
        trajectory: Trajectory,
        period: float,
        horizon: float,
        design: LowLevelDesign = LowLevelDesign(),
        props: MassProperties | None = None,
        mu: float = 0.8,
        name: str = "low",
        props_along: PropsAlong | None = None,
    ) -> None:
        self.name = name
        self.design = design
        self.period = period
        self.trajectory = trajectory
        self.limits = DriverLimits.of(robot)
        props = props or robot.mass_properties
        nominal = WheelModel.nominal(robot, props, period)
        self.nominal = nominal
        self.steps = int(math.ceil(horizon / period)) + 2
        speeds = slip_compensated_speeds(robot, props, mu, props_along) if design.slip_compensation else kinematic_speeds
        head = int(math.ceil(0.5 * max(period, design.preview) / period)) + 2
        refs = shaped_references(trajectory, period, np.arange(-head, self.steps + 2), design.preview, speeds)
        self.ref_r: list[float] = refs[0][head:].tolist()
        self.ref_l: list[float] = refs[1][head:].tolist()
        heads = (float(refs[0][:head].sum() * period), float(refs[1][:head].sum() * period))
        self._vmax = self.limits.voltage_max
        self.end_step = int(math.ceil((trajectory.duration + 0.5 * max(period, design.preview) + period) / period))
        if design.adaptation is None:
            self.wheels: tuple[WheelPid | AdaptiveWheelPid, ...] = tuple(
                WheelPid(nominal, design.poles, period, self.limits, design.feedforward) for _ in range(2)
            )
        else:
            self.wheels = tuple(
                AdaptiveWheelPid(nominal, design.poles, period, self.limits, design.adaptation, design.feedforward)
                for _ in range(2)
            )
        for wheel, angle in zip(self.wheels, heads):
            pid = wheel.pid if isinstance(wheel, AdaptiveWheelPid) else wheel
            pid.angle_error = angle  # the centred window starts before t = 0: the wheels start that far behind
        self.telemetry = np.zeros(len(self.telemetry_names))
        self._k = 0
        self._schedule = self._model_schedule(robot, trajectory, props_along) if design.model_schedule else []
        self._next_model = 0

    def _model_schedule(self, robot: Robot, trajectory: Trajectory, props_along: PropsAlong | None) -> list[tuple[int, WheelModel]]:
        """(control step, wheel model) at each change of the loads on board along the plan."""
        if self.design.adaptation is not None:
            raise ValueError("model_schedule is for the fixed-gain PID (LowLevelDesign(adaptation=None))")
        t = np.minimum(np.arange(self.steps + 2) * self.period, trajectory.duration)
        if props_along is None:
            return []
        mass, (xg, yg, _), izz = props_along(trajectory.at_time(t).s)
        changes = np.flatnonzero(np.diff(np.stack([mass, xg, yg, izz]), axis=1).any(axis=0)) + 1
        return [
            (int(k), WheelModel.of_body(robot, float(mass[k]), float(xg[k]), float(yg[k]), float(izz[k]), self.period))
            for k in [0, *changes.tolist()]
        ]

    @property
    def finished(self) -> bool:
        """True once the reference has come to its end (plus half the preview window)."""
        return self._k > self.end_step

    def step(self, reading: SensorReadingLike) -> tuple[float, float]:
        """Voltages (V, right then left) for the next period from the encoder speeds of ``reading``."""
        k = min(max(int(round(reading.t / self.period)), 0), self.steps)
        self._k = k
        while self._next_model < len(self._schedule) and self._schedule[self._next_model][0] <= k:
            model = self._schedule[self._next_model][1]
            for wheel in self.wheels:
                assert isinstance(wheel, WheelPid)  # the schedule is for fixed gains (checked when built)
                wheel.set_model(model)
            self._next_model += 1
        ref_r, ref_l = self.ref_r, self.ref_l
        right, left = self.wheels
        v_r = right.step(ref_r[k], ref_r[k + 1], reading.omega_r)
        v_l = left.step(ref_l[k], ref_l[k + 1], reading.omega_l)
        vmax = self._vmax
        # The wheel controllers clip to the driver window; a last guard (also against NaN):
        if not -vmax <= v_r <= vmax:
            v_r = sanitize_voltage(v_r, -vmax, vmax)
        if not -vmax <= v_l <= vmax:
            v_l = sanitize_voltage(v_l, -vmax, vmax)
        mr, ml = right.model, left.model
        tel = self.telemetry
        tel[LowTelemetry.REF_R], tel[LowTelemetry.REF_L] = ref_r[k], ref_l[k]
        tel[LowTelemetry.GAIN_R], tel[LowTelemetry.GAIN_L] = mr.static_gain, ml.static_gain
        tel[LowTelemetry.B1_R], tel[LowTelemetry.B1_L] = mr.b1, ml.b1
        return v_r, v_l
