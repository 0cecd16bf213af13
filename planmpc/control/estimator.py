"""Body-motion estimate from the pose measurement and the IMU, independent of the wheels.

An extended Kalman filter of the reference point (the driven-axle midpoint):
state ``(X, Y, theta, u, v)`` (world position m, heading rad, body-frame
forward and lateral velocity m/s). Every control period it predicts with the
IMU (yaw rate ``r`` from the gyro; ``du/dt = a_x + v r`` and
``dv/dt = a_y - u r`` from the body-frame accelerometer, which measures the
reference point's acceleration); when a pose measurement arrives it corrects
with (X, Y, theta). The wheel encoders are deliberately not used: slip is
detected by comparing them with this estimate, so it must not depend on them.

Assumptions: the IMU sits at the reference point, is aligned with the body
axes and has no bias (the simulator's IMU); the pose has independent
Gaussian errors. Process noise comes from the sensor noise levels plus a
floor that covers the discretisation of the prediction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class ImuPoseReading(Protocol):
    """The sensor fields the estimator reads (see :class:`planmpc.sim.sensors.SensorReading`; read-only)."""

    @property
    def t(self) -> float: ...
    @property
    def gyro(self) -> float: ...
    @property
    def accel_x(self) -> float: ...
    @property
    def accel_y(self) -> float: ...
    @property
    def pose(self) -> tuple[float, float, float] | None: ...


@dataclass(frozen=True)
class EstimatorNoise:
    """Noise levels the filter is tuned with (standard deviations).

    Attributes
    ----------
    pose : position (m)
    heading : heading (rad)
    gyro : yaw rate (rad/s)
    accel : each accelerometer axis (m/s^2)
    accel_floor : added to ``accel`` as process noise for the prediction's
        discretisation and unmodelled motion (m/s^2)
    """

    pose: float = 0.01
    heading: float = 0.01
    gyro: float = 0.005
    accel: float = 0.05
    accel_floor: float = 0.02


@dataclass(frozen=True)
class BodyEstimate:
    """The filter's estimate at one instant.

    Attributes
    ----------
    x, y, heading : pose of the reference point (m, m, rad)
    u, v : body-frame forward and lateral velocity of the reference point (m/s)
    r : yaw rate (rad/s), the gyro reading
    ax, ay : body-frame acceleration of the reference point (m/s^2), the accelerometer
    std_u, std_v : standard deviations of u and v (m/s) from the filter's covariance
    """

    x: float
    y: float
    heading: float
    u: float
    v: float
    r: float
    ax: float
    ay: float
    std_u: float
    std_v: float


class YawRateDerivative:
    """The gyro's derivative (rad/s^2): a finite difference, smoothed by a first-order filter.

    ``value += SMOOTHING * ((r - r_prev) / period - value)`` each period: a
    time constant of about ``period / SMOOTHING`` (50 ms at the default 10 ms), short
    against a yaw transient, long enough to average the gyro's noise. The slip
    detector and the friction belief each keep one (both need the body's yaw
    acceleration for :func:`planmpc.quasistatic.body_contact_forces`).

    Parameters
    ----------
    period
        Control period (s).
    """

    #: Weight of the newest finite difference (-).
    SMOOTHING = 0.2

    def __init__(self, period: float) -> None:
        self.period = period
        self.value = 0.0
        self._prev: float | None = None

    def update(self, r: float) -> float:
        """Take the yaw rate ``r`` (rad/s) of this period; returns the smoothed derivative (rad/s^2)."""
        if self._prev is not None:
            self.value += self.SMOOTHING * ((r - self._prev) / self.period - self.value)
        self._prev = r
        return self.value


class BodyEstimator:
    """EKF of pose and body velocity from pose measurements and the IMU.

    Parameters
    ----------
    pose
        Initial pose (X, Y, theta) in m, m, rad.
    period
        Control period (s): the prediction step.
    noise
        Noise levels.
    velocity
        Initial (u, v) (m/s); the robot starts at rest by default.
    """

    def __init__(
        self,
        pose: tuple[float, float, float],
        period: float,
        noise: EstimatorNoise = EstimatorNoise(),
        velocity: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        self.period = period
        self.noise = noise
        self.state = np.array([pose[0], pose[1], pose[2], velocity[0], velocity[1]], dtype=float)
        self.cov = np.diag([noise.pose**2, noise.pose**2, noise.heading**2, 0.01**2, 0.01**2])
        q_acc = (noise.accel + noise.accel_floor) ** 2 * period
        self._q = np.diag([1e-8, 1e-8, noise.gyro**2 * period, q_acc, q_acc])
        self._r = np.diag([noise.pose**2, noise.pose**2, noise.heading**2])
        self._h = np.zeros((3, 5))
        self._h[0, 0] = self._h[1, 1] = self._h[2, 2] = 1.0
        self._eye = np.eye(5)  # built once: np.eye costs more than this filter's arithmetic
        self.last = self._estimate(0.0, 0.0, 0.0)

    def _estimate(self, r: float, ax: float, ay: float) -> BodyEstimate:
        s, P = self.state, self.cov
        return BodyEstimate(
            float(s[0]), float(s[1]), float(s[2]), float(s[3]), float(s[4]), r, ax, ay,
            math.sqrt(max(P[3, 3], 0.0)), math.sqrt(max(P[4, 4], 0.0)),
        )

    def update(self, reading: ImuPoseReading) -> BodyEstimate:
        """Fold in one control period's readings: IMU prediction, then the pose, if one arrived."""
        T = self.period
        r, ax, ay = reading.gyro, reading.accel_x, reading.accel_y
        if not all(math.isfinite(v) for v in (r, ax, ay)):
            r, ax, ay = 0.0, 0.0, 0.0  # a broken IMU sample: coast on the model
        X, Y, th, u, v = self.state
        c, s = math.cos(th), math.sin(th)
        self.state = np.array(
            [X + (u * c - v * s) * T, Y + (u * s + v * c) * T, th + r * T, u + (ax + v * r) * T, v + (ay - u * r) * T]
        )
        F = self._eye.copy()
        F[0, 2], F[0, 3], F[0, 4] = (-u * s - v * c) * T, c * T, -s * T
        F[1, 2], F[1, 3], F[1, 4] = (u * c - v * s) * T, s * T, c * T
        F[3, 4] = r * T
        F[4, 3] = -r * T
        self.cov = F @ self.cov @ F.T + self._q
        if reading.pose is not None and all(math.isfinite(p) for p in reading.pose):
            z = np.asarray(reading.pose, dtype=float)
            innov = z - self.state[:3]
            innov[2] = (innov[2] + math.pi) % (2 * math.pi) - math.pi
            # H selects the pose, H = [I_3 0]: H P H^T, P H^T and K H are slices (the same numbers as the products)
            P = self.cov
            S = P[:3, :3] + self._r
            K = P[:, :3] @ np.linalg.inv(S)
            self.state = self.state + K @ innov
            i_kh = self._eye.copy()
            i_kh[:, :3] -= K
            self.cov = i_kh @ P
            self.cov = 0.5 * (self.cov + self.cov.T)
        self.last = self._estimate(r, ax, ay)
        return self.last
