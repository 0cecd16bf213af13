"""The high level on top of the adaptive low level: NMPC path tracking, with or without friction awareness.

Two controllers share this class:

- ``nmpc`` (``friction_aware=False``): the NMPC follows the planned trajectory
  with position feedback from the body estimate, its friction circles at the
  floor's nominal mu, and hands wheel-speed references to the adaptive PIDs.
  No slip detection: the ablation that shows what friction awareness adds.
- ``combined`` (``friction_aware=True``): everything. Slip is detected from the
  encoders against the wheel-independent body estimate, each slip event
  teaches a friction map along the path, the NMPC's friction circles use that
  map stage by stage, and every time the map changes the rest of the path is
  re-timed by the planner at the learned friction and handed to the NMPC as
  its reference. Ahead of the last slip the map returns to the nominal mu
  (:mod:`.slip`), and so does the speed.

Per control period (the low level's rate): update the body estimate with the
IMU and the pose; detect slip and learn friction; solve the NMPC when due
(every ``NmpcSettings.dt``); read wheel-speed references off its plan at the
middle of the last and of the next period (the encoders measure period means);
step both adaptive PIDs.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Callable, Protocol

import numpy as np
from numpy.typing import NDArray

from ..planning.replan import Planner, replan
from ..planning.trajectory import Trajectory
from ..problem import Problem
from .adaptive_pid import AdaptationSettings, AdaptiveWheelPid
from .base import DriverLimits, SensorReadingLike, sanitize_voltage
from .estimator import BodyEstimator, EstimatorNoise, ImuPoseReading
from .nmpc.ocp import Ocp
from .nmpc.settings import NmpcSettings, SolveMode
from .nmpc.tracker import NmpcTracker
from .slip import FrictionEstimator, FrictionSettings, SlipDetector, SlipSettings
from .wheel_model import PoleDesign, WheelModel

if TYPE_CHECKING:
    from ..sim.result import MpcStats

FloatArray = NDArray[np.float64]

#: Time (s) past the end of its reference after which a controller at the goal has finished.
REFERENCE_GRACE = 0.5


class Reading(SensorReadingLike, ImuPoseReading, Protocol):
    """What the high level reads each period: encoders, IMU and (sometimes) the pose."""


class HighLevelController:
    """NMPC + adaptive wheel PIDs (+ slip detection, friction map and replanning when friction-aware).

    Parameters
    ----------
    problem
        The problem (the nominal robot, path, loads; the floor's nominal mu).
    trajectory
        The initial reference (on the full path).
    period
        Control period of the low level (s).
    horizon
        Time limit of the run (s).
    friction_aware
        The combined controller (True) or the NMPC ablation (False).
    planner
        Re-timing of the rest of the path (the optimal planner) for replanning and fallbacks.
    mode
        NMPC solution mode: real-time iteration (default) or converged.
    settings, slip_settings, friction_settings
        Design values.
    ocp
        A prebuilt OCP for ``settings`` (building takes a fraction of a second).
    name
        Name reported by the simulator.
    """

    telemetry_names = ("ref_r", "ref_l", "mu_est", "slipping", "s_est", "u_est", "v_est", "kappa_r", "kappa_l", "replans")

    def __init__(
        self,
        problem: Problem,
        trajectory: Trajectory,
        period: float,
        horizon: float,
        *,
        friction_aware: bool,
        planner: Planner | None = None,
        mode: SolveMode = SolveMode.RTI,
        settings: NmpcSettings = NmpcSettings(),
        slip_settings: SlipSettings | None = None,
        friction_settings: FrictionSettings = FrictionSettings(),
        ocp: Ocp | None = None,
        name: str = "combined",
    ) -> None:
        self.name = name
        self.problem = problem
        self.period = period
        self.horizon = horizon
        self.friction_aware = friction_aware
        self.planner = planner
        robot = problem.robot
        sensors = problem.sensors
        start = problem.path.start
        noise = EstimatorNoise(sensors.pose_noise, sensors.heading_noise, sensors.gyro_noise, sensors.accel_noise)
        self.estimator = BodyEstimator((start.x, start.y, start.heading), period, noise, (problem.v_start, 0.0))
        self.mu_nominal = problem.surface.mu
        self.slip = SlipDetector(robot, slip_settings or SlipSettings.for_problem(problem, period))
        self.friction = FrictionEstimator(robot, self.mu_nominal, friction_settings)
        self._version = 0
        self.replans = 0
        self.tracker = NmpcTracker(
            problem, trajectory, settings, mode, fallback=self._retime if planner is not None else None, ocp=ocp
        )
        limits = DriverLimits.of(robot)
        nominal = WheelModel.nominal(robot, robot.mass_properties, period)
        self.wheels = tuple(AdaptiveWheelPid(nominal, PoleDesign(), period, limits, AdaptationSettings()) for _ in range(2))
        self._vmax = limits.voltage_max
        self._s_reached = 0.0
        self.telemetry = np.zeros(len(self.telemetry_names))
        self._t = 0.0

    # -- friction map and replanning ------------------------------------------
    def _mu_along(self) -> Callable[[FloatArray], FloatArray]:
        if self.friction_aware:
            return self.friction.mu_along
        mu = self.mu_nominal
        return lambda s: np.full(np.shape(s), mu)

    def _retime(self, s: float, v: float) -> Trajectory | None:
        """The rest of the path re-timed at the friction map (the nominal floor when not aware)."""
        if self.planner is None:
            return None
        surface = self.friction.surface() if self.friction_aware else None
        self.replans += 1
        return replan(self.problem, s, v, self.planner, surface)

    @property
    def mu_estimate(self) -> float | None:
        """The friction estimate at the robot's position (None for the ablation, which has none)."""
        return self.friction.mu_at(self.tracker.s) if self.friction_aware else None

    def mpc_stats(self) -> "MpcStats":
        """The NMPC's solve statistics for the simulation result."""
        from ..sim.result import MpcStats

        return MpcStats(**self.tracker.stats.summary())

    @property
    def finished(self) -> bool:
        """True once the robot has reached the end of the path and its reference has ended."""
        done = self.tracker.at_goal and self._t > self.tracker.reference_end + REFERENCE_GRACE
        return done or self._t > self.horizon

    def step(self, reading: Reading) -> tuple[float, float]:
        """Voltages (V, right then left) for the next control period."""
        t = reading.t
        self._t = t
        est = self.estimator.update(reading)
        self._s_reached = max(self._s_reached, self.tracker.s)
        props = self.problem.mass_properties_at(self._s_reached)
        tel = self.telemetry
        if self.friction_aware:
            state = self.slip.update(reading.omega_r, reading.omega_l, est, props, self.friction.mu_at(self.tracker.s))
            self.friction.update(self.tracker.s, state.slipping, est, props, self.period)
            if self.friction.version != self._version and self.planner is not None:
                self._version = self.friction.version
                new = self._retime(self.tracker.s, max(est.u, 0.0))
                if new is not None:
                    self.tracker.set_reference(new, t)
            tel[2], tel[3], tel[7], tel[8] = self.friction.mu_at(self.tracker.s), float(state.slipping), state.kappa_r, state.kappa_l
        else:
            tel[2], tel[3], tel[7], tel[8] = math.nan, 0.0, math.nan, math.nan
        self.tracker.update(t, est, self._mu_along(), props)
        half = 0.5 * self.period
        r_now = self.tracker.wheel_speeds(t - half)
        r_next = self.tracker.wheel_speeds(t + half)
        right, left = self.wheels
        vmax = self._vmax
        v_r = sanitize_voltage(right.step(r_now[0], r_next[0], reading.omega_r), -vmax, vmax)
        v_l = sanitize_voltage(left.step(r_now[1], r_next[1], reading.omega_l), -vmax, vmax)
        tel[0], tel[1], tel[4], tel[5], tel[6], tel[9] = r_now[0], r_now[1], self.tracker.s, est.u, est.v, self.replans
        return v_r, v_l
