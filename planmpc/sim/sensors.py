"""The robot's sensors: wheel encoders, a pose measurement and an IMU, all seeded.

Models and assumptions
----------------------
- Encoders: the wheel angle is quantised to ``encoder_counts`` per
  revolution (floor); the wheel speed is the count difference over one
  control period (a backward difference: the mean speed of the last period,
  quantised to ``2 pi / (counts T)``). No other encoder noise.
- Pose (localisation): position and heading of the reference point with
  Gaussian noise, every ``round(1 / (pose_rate T))`` control periods, no
  latency.
- IMU at the reference point, every control period: yaw rate and the
  body-frame acceleration (x, y) with Gaussian noise, no bias.
- All readings are taken at the sampling instant, before the controller
  computes the voltages for the next period.
- One ``numpy.random.Generator(seed)`` draws all noise, six standard normal
  numbers per period (drawn in blocks), so a seed determines the whole run.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..dynamics.model import Output, State
from ..run_settings import SensorSettings

FloatArray = NDArray[np.float64]

#: Noise is drawn this many periods at a time.
_BLOCK = 1024
_X, _Y, _HEADING, _R = int(State.X), int(State.Y), int(State.HEADING), int(State.R)
_ANGLE_R, _ANGLE_L = int(State.ANGLE_R), int(State.ANGLE_L)
_AX, _AY = int(Output.AX), int(Output.AY)


class SensorReading(NamedTuple):
    """What the controller sees at one sampling instant (immutable).

    Attributes
    ----------
    t : time (s)
    counts_r, counts_l : cumulative encoder counts (-)
    omega_r, omega_l : wheel speeds from the encoders (rad/s)
    gyro : yaw rate (rad/s)
    accel_x, accel_y : body-frame acceleration of the reference point (m/s^2)
    pose : (x, y, heading) in m, m, rad when a pose measurement arrived at this
        instant, else None
    """

    t: float
    counts_r: int
    counts_l: int
    omega_r: float
    omega_l: float
    gyro: float
    accel_x: float
    accel_y: float
    pose: tuple[float, float, float] | None


class Sensors:
    """Sensor models of :mod:`planmpc.sim.sensors`.

    Parameters
    ----------
    settings
        Resolutions, rates and noise levels.
    period
        Control period (s).
    seed
        Seed of the noise generator.
    state
        Initial plant state (NX,), to zero the encoders' previous counts.
    """

    def __init__(self, settings: SensorSettings, period: float, seed: int, state: FloatArray) -> None:
        self.settings = settings
        self.period = period
        self.rng = np.random.default_rng(seed)
        self._per_rad = settings.encoder_counts / (2.0 * math.pi)
        self._rad_per_count_rate = 2.0 * math.pi / (settings.encoder_counts * period)
        self.pose_every = max(1, round(1.0 / (settings.pose_rate * period)))
        self._prev = (self._counts(state[State.ANGLE_R]), self._counts(state[State.ANGLE_L]))
        self._k = 0
        self._noise: list[list[float]] = []

    def _counts(self, angle: float) -> int:
        return math.floor(float(angle) * self._per_rad)

    def read(self, t: float, state: FloatArray, outputs: FloatArray) -> SensorReading:
        """Sample the sensors at time ``t`` (s) from the plant ``state`` (NX,) and ``outputs`` (NY,)."""
        s = self.settings
        if not self._noise:
            self._noise = self.rng.standard_normal((_BLOCK, 6)).tolist()[::-1]
        noise = self._noise.pop()
        cr, cl = self._counts(state[_ANGLE_R]), self._counts(state[_ANGLE_L])
        wr = (cr - self._prev[0]) * self._rad_per_count_rate
        wl = (cl - self._prev[1]) * self._rad_per_count_rate
        self._prev = (cr, cl)
        pose = None
        if self._k % self.pose_every == 0:
            pose = (
                float(state[_X]) + s.pose_noise * noise[0],
                float(state[_Y]) + s.pose_noise * noise[1],
                float(state[_HEADING]) + s.heading_noise * noise[2],
            )
        self._k += 1
        return SensorReading(
            t,
            cr,
            cl,
            wr,
            wl,
            float(state[_R]) + s.gyro_noise * noise[3],
            float(outputs[_AX]) + s.accel_noise * noise[4],
            float(outputs[_AY]) + s.accel_noise * noise[5],
            pose,
        )
