"""Simulation and sensor settings: the ``[sim]`` and ``[sensors]`` tables of a problem file.

Plain frozen dataclasses (no heavy imports), read by :mod:`planmpc.loader`,
held by :class:`planmpc.problem.Problem` and documented key by key in
docs/problem-format.md; the simulator (:mod:`planmpc.sim`) reads them. They
live beside the problem, not in ``sim/``, because they are problem-file
tables (``planmpc.sim.config`` re-exports them).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

LoadPickup = Literal["at_rest", "moving"]
LOAD_PICKUPS: tuple[LoadPickup, ...] = ("at_rest", "moving")


@dataclass(frozen=True)
class SimSettings:
    """How the closed loop is simulated.

    Attributes
    ----------
    control_period : controller period (s); voltages are held over it (zero-order hold)
    max_step : largest plant integration step (s), RK4; see planmpc.dynamics.integrator
    goal_tolerance : a run completes when it ends at rest within this distance of the goal (m)
    lost_distance : a run ends, not completed, when the reference point is farther
        than this from the nominal path (m)
    time_margin : a run ends at the reference's duration plus this (s) if it has
        not come to rest by then
    window : the path projection searches this far behind and ahead of the
        previous projection (m), so loops are followed and not short-cut
    load_pickup : how a load arrives: "moving" (with the robot's velocity: only
        the mass properties change, as the planners assume) or "at_rest" (an
        inelastic impact that conserves momentum: the robot slows down, the
        wheels slip); see planmpc.dynamics.loads
    """

    control_period: float = 0.01
    max_step: float = 0.001
    goal_tolerance: float = 0.1
    lost_distance: float = 1.0
    time_margin: float = 5.0
    window: float = 1.0
    load_pickup: LoadPickup = "moving"


@dataclass(frozen=True)
class SensorSettings:
    """The robot's sensors; all noise is Gaussian, zero mean, seeded per run.

    Attributes
    ----------
    encoder_counts : encoder counts per wheel revolution (-); 20480 is a
        512-line quadrature encoder on the motor shaft behind the 20:1 gear
    pose_rate : rate of the pose measurement (position and heading, e.g. from
        localisation), Hz; rounded to a whole number of control periods
    pose_noise : standard deviation of each position coordinate (m)
    heading_noise : standard deviation of the heading (rad)
    gyro_noise : standard deviation of the yaw-rate gyro, read every control period (rad/s)
    accel_noise : standard deviation of each accelerometer axis, read every control period (m/s^2)
    """

    encoder_counts: int = 20480
    pose_rate: float = 20.0
    pose_noise: float = 0.01
    heading_noise: float = 0.01
    gyro_noise: float = 0.005
    accel_noise: float = 0.05
