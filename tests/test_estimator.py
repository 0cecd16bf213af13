"""The wheel-independent body estimate: converges, tracks, and its covariance matches its error."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from planmpc.control.estimator import BodyEstimator, EstimatorNoise


@dataclass
class Reading:
    t: float
    gyro: float
    accel_x: float
    accel_y: float
    pose: tuple[float, float, float] | None
    omega_r: float = 0.0
    omega_l: float = 0.0


def drive(seconds: float, accel, yaw_rate, seed: int = 0, period: float = 0.01, pose_every: int = 5):
    """Simulate a rigid unicycle (no side slip) and noisy sensors; yield (truth, reading)."""
    rng = np.random.default_rng(seed)
    noise = EstimatorNoise()
    X = Y = th = u = 0.0
    for k in range(int(seconds / period)):
        t = k * period
        a, r = accel(t), yaw_rate(t)
        sub = 20
        for _ in range(sub):
            dt = period / sub
            X += u * math.cos(th) * dt
            Y += u * math.sin(th) * dt
            th += r * dt
            u += a * dt
        pose = None
        if k % pose_every == 0:
            pose = (X + noise.pose * rng.standard_normal(), Y + noise.pose * rng.standard_normal(), th + noise.heading * rng.standard_normal())
        reading = Reading(
            t + period,
            r + noise.gyro * rng.standard_normal(),
            a + noise.accel * rng.standard_normal(),
            u * r + noise.accel * rng.standard_normal(),
            pose,
        )
        yield (X, Y, th, u), reading


def test_tracks_velocity_without_the_wheels():
    est = BodyEstimator((0.0, 0.0, 0.0), 0.01)
    errors, stds = [], []
    for truth, reading in drive(8.0, lambda t: 1.0 if t < 1.5 else (-0.5 if t > 5 else 0.0), lambda t: 0.8 * math.sin(t)):
        e = est.update(reading)
        if reading.t > 1.0:
            errors.append(e.u - truth[3])
            stds.append(e.std_u)
            assert abs(e.v) < 0.1
            assert math.hypot(e.x - truth[0], e.y - truth[1]) < 0.03
    errors = np.array(errors)
    assert np.sqrt(np.mean(errors**2)) < 0.05
    # the filter's own standard deviation is the right size: 95% of errors within 2 sigma
    assert np.mean(np.abs(errors) < 2 * np.array(stds)) > 0.9


def test_rejects_non_finite_imu_samples():
    est = BodyEstimator((1.0, 2.0, 0.5), 0.01)
    e = est.update(Reading(0.01, float("nan"), 0.0, 0.0, None))
    assert math.isfinite(e.x) and e.heading == pytest.approx(0.5)


def test_yaw_rate_derivative_follows_a_ramp_and_starts_at_zero():
    from planmpc.control.estimator import YawRateDerivative

    d = YawRateDerivative(0.01)
    assert d.update(0.3) == 0.0  # no difference yet
    values = [d.update(0.3 + 2.0 * 0.01 * k) for k in range(1, 200)]
    assert values[0] == pytest.approx(YawRateDerivative.SMOOTHING * 2.0)
    assert values[-1] == pytest.approx(2.0, rel=1e-9)
    assert all(b >= a - 1e-12 for a, b in zip(values, values[1:]))  # a first-order approach, no overshoot
