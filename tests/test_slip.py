"""Slip detection: delay, false alarms on noisy data, hysteresis, lateral slides."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planmpc.control.estimator import BodyEstimate, BodyEstimator
from planmpc.control.slip import SlipDetector, SlipSettings
from planmpc.robot import paper_robot

from .test_estimator import drive

ROBOT = paper_robot()
R, HALF = ROBOT.wheel_radius, ROBOT.track / 2
QUANT = 2 * math.pi / (20480 * 0.01)  # encoder speed resolution (rad/s) at 100 Hz


#: Static load of one driven wheel (N) and the tyres' slip stiffness per unit load.
N_WHEEL = 0.5 * ROBOT.mass * 9.81 * ROBOT.lf / ROBOT.wheelbase
K_SLIP = ROBOT.tyre.slip_stiffness


def encoders(u: float, r: float, spin: float = 0.0, rng=None, accel: float = 0.0) -> tuple[float, float]:
    """Encoder wheel speeds (quantised) for body motion (u, r), the tyres' compliance at ``accel``
    (linear: slip = F / (k N), F = m a / 2) and a rim-speed excess ``spin`` (m/s)."""
    kappa = ROBOT.mass * accel / (2 * K_SLIP * N_WHEEL)
    wr = ((u + r * HALF) * (1 + kappa) + spin) / R
    wl = ((u - r * HALF) * (1 + kappa) + spin) / R
    jitter = rng.uniform(0, 1, 2) if rng is not None else (0.5, 0.5)
    return math.floor(wr / QUANT + jitter[0]) * QUANT, math.floor(wl / QUANT + jitter[1]) * QUANT


def run(seconds, accel, yaw, spin=lambda t: 0.0, seed=0):
    est = BodyEstimator((0.0, 0.0, 0.0), 0.01)
    det = SlipDetector(ROBOT, SlipSettings.for_sensors(20480, 0.01, R, 0.05, 0.005))
    rng = np.random.default_rng(seed + 100)
    out = []
    for truth, reading in drive(seconds, accel, yaw, seed=seed):
        e = est.update(reading)
        wr, wl = encoders(truth[3], yaw(reading.t), spin(reading.t), rng, accel(reading.t - 0.01))
        out.append((reading.t, det.update(wr, wl, e)))
    return out


@pytest.mark.parametrize("seed", range(4))
def test_no_false_alarms_when_gripping(seed):
    # accelerate, cruise, turn both ways, brake: 20 s of noisy data without slip
    accel = lambda t: 1.2 if t < 1.5 else (-1.2 if 18.0 < t < 19.5 else 0.0)  # noqa: E731
    yaw = lambda t: 1.2 * math.sin(0.7 * t)  # noqa: E731
    states = run(20.0, accel, yaw, seed=seed)
    assert not any(s.slipping for _, s in states)
    assert max(s.excess for t, s in states if t > 0.5) < 0.8


@pytest.mark.parametrize("seed", range(4))
def test_detects_wheel_spin_quickly(seed):
    # wheels start spinning at t = 3 s: the rim speed runs ahead of the body at 2 m/s^2
    spin = lambda t: max(0.0, 2.0 * (t - 3.0))  # noqa: E731
    states = run(4.0, lambda t: 0.5 if t < 2 else 0.0, lambda t: 0.0, spin=spin, seed=seed)
    first = next(t for t, s in states if s.slipping)
    assert 3.0 < first < 3.2  # detection delay under 0.2 s
    assert all(s.slipping for t, s in states if t > first)


def test_hysteresis_switches_off_after_grip_returns():
    spin = lambda t: 0.5 if 2.0 < t < 2.5 else 0.0  # noqa: E731
    states = run(4.0, lambda t: 0.8 if t < 1.2 else 0.0, lambda t: 0.0, spin=spin)
    on = [t for t, s in states if s.slipping]
    assert on and 2.0 < on[0] < 2.1
    assert 2.5 < on[-1] < 3.0  # off after the growth window (0.2 s) and off_count samples (0.2 s)


def test_lateral_slide_detected():
    est = BodyEstimate(0, 0, 0, 1.5, 0.4, 1.0, 0.0, 1.5, 0.02, 0.02)
    det = SlipDetector(ROBOT)
    wr, wl = (1.5 + HALF) / R, (1.5 - HALF) / R
    states = [det.update(wr, wl, est) for _ in range(5)]
    assert not states[1].slipping and states[-1].slipping
