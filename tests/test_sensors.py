"""Sensors: encoder quantisation, pose rate, seeded noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planmpc.dynamics.model import NX, NY, State
from planmpc.run_settings import SensorSettings
from planmpc.sim.sensors import Sensors


def states(n: int, w: float = 10.0, dt: float = 0.01) -> list[np.ndarray]:
    out = []
    for k in range(n):
        x = np.zeros(NX)
        x[State.ANGLE_R] = x[State.ANGLE_L] = w * k * dt
        x[State.X], x[State.R] = 0.1 * k, 0.5
        out.append(x)
    return out


def test_encoder_speed_is_quantised_and_unbiased():
    s = SensorSettings()
    sensors = Sensors(s, 0.01, 0, np.zeros(NX))
    quantum = 2 * math.pi / (s.encoder_counts * 0.01)
    readings = [sensors.read(0.01 * k, x, np.zeros(NY)) for k, x in enumerate(states(200))]
    w = np.array([r.omega_r for r in readings[1:]])
    assert np.allclose(w / quantum, np.round(w / quantum))
    assert w.mean() == pytest.approx(10.0, abs=quantum / 10)
    assert np.all(np.abs(w - 10.0) <= quantum)


def test_pose_rate_and_seeded_noise():
    s = SensorSettings(pose_rate=20.0, pose_noise=0.01, heading_noise=0.02, gyro_noise=0.1)
    def run(seed):
        sensors = Sensors(s, 0.01, seed, np.zeros(NX))
        return [sensors.read(0.01 * k, x, np.zeros(NY)) for k, x in enumerate(states(100))]
    a, b, c = run(1), run(1), run(2)
    assert a == b and a != c
    poses = [r.pose for r in a]
    assert sum(p is not None for p in poses) == 20  # every 5th period at 20 Hz and 100 Hz
    err = np.array([p[0] - 0.1 * k for k, p in enumerate(poses) if p is not None])
    assert err.std() == pytest.approx(0.01, rel=0.4)  # 20 samples: a loose window; the 6000-sample test is tight
    gyro = np.array([r.gyro for r in a])
    assert gyro.mean() == pytest.approx(0.5, abs=0.05) and gyro.std() == pytest.approx(0.1, rel=0.25)


def test_every_noise_has_its_standard_deviation_and_no_bias():
    """Each channel's noise, over 6000 readings, has the set standard deviation within 6 % and a mean within 4 sigma."""
    s = SensorSettings(pose_rate=100.0, pose_noise=0.02, heading_noise=0.03, gyro_noise=0.004, accel_noise=0.07)
    n = 6000
    sensors = Sensors(s, 0.01, 9, np.zeros(NX))
    state = np.zeros(NX)
    state[State.X], state[State.Y], state[State.HEADING], state[State.R] = 1.0, -2.0, 0.5, 0.3
    out = np.zeros(NY)
    from planmpc.dynamics.model import Output

    out[Output.AX], out[Output.AY] = 0.4, -0.2
    readings = [sensors.read(0.01 * k, state, out) for k in range(n)]
    assert all(r.pose is not None for r in readings)  # 100 Hz pose at a 100 Hz control rate
    channels = {
        "x": ([r.pose[0] for r in readings], 1.0, s.pose_noise),
        "y": ([r.pose[1] for r in readings], -2.0, s.pose_noise),
        "heading": ([r.pose[2] for r in readings], 0.5, s.heading_noise),
        "gyro": ([r.gyro for r in readings], 0.3, s.gyro_noise),
        "accel_x": ([r.accel_x for r in readings], 0.4, s.accel_noise),
        "accel_y": ([r.accel_y for r in readings], -0.2, s.accel_noise),
    }
    for name, (values, truth, sigma) in channels.items():
        err = np.asarray(values) - truth
        assert err.std() == pytest.approx(sigma, rel=0.06), name
        assert abs(err.mean()) < 4 * sigma / math.sqrt(n), name
    # the channels draw independent noise
    xs, hs = np.asarray(channels["x"][0]) - 1.0, np.asarray(channels["heading"][0]) - 0.5
    assert abs(np.corrcoef(xs, hs)[0, 1]) < 0.06


def test_zero_noise_is_exact():
    s = SensorSettings(pose_rate=100.0, pose_noise=0.0, heading_noise=0.0, gyro_noise=0.0, accel_noise=0.0)
    sensors = Sensors(s, 0.01, 3, np.zeros(NX))
    state = np.zeros(NX)
    state[State.X], state[State.HEADING], state[State.R] = 2.0, -1.0, 0.2
    r = sensors.read(0.0, state, np.zeros(NY))
    assert r.pose == (2.0, 0.0, -1.0) and r.gyro == 0.2 and (r.accel_x, r.accel_y) == (0.0, 0.0)
