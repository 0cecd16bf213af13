"""The high level on top of the adaptive low level: NMPC path following with a friction belief.

One class, four controllers (:mod:`.registry`), which differ only in what
they believe of the floor (:mod:`.friction_belief`):

- ``combined``: slip is detected from the encoders against the
  wheel-independent body estimate (:mod:`.slip`); the belief is learned from
  slip and grip (:class:`~.friction_belief.FrictionBelief`);
- ``nmpc``: the nominal floor everywhere, no slip detection: the ablation that
  shows what friction awareness adds;
- ``perfect-detection``: handed each patch's true mu the instant a wheel
  touches it: isolates the detection delay from the reaction;
- ``clairvoyant``: the whole floor known from the start (and its first plan
  made on it): an upper reference.

Per control period (the low level's rate): update the body estimate with the
IMU and the pose; detect slip and update the belief; whenever the belief
changes, re-time the rest of the path on it (the velocity plan the NMPC
prefers; planned at the NMPC's own friction margin, so that it asks for no
more than the NMPC allows; with the curves ahead at the speed a patch could
carry, the worst met so far or, while the floor is unproven, a cautious
fraction of the prior, :mod:`.curve_hazard`; a cautious plan is also re-timed
when the robot has fallen so far behind it that it would end within
``HazardSettings.lag_margin`` of the time limit); at the goal, take no evidence
(nothing is left to plan); solve the NMPC when due (every
``NmpcSettings.dt``), its friction circles at the belief stage by stage; read
wheel-speed references off its plan at the middle of the last and of the
next period (the encoders measure period means); step both adaptive PIDs.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
from numpy.typing import NDArray

from ..path_projection import PathTracker
from ..planning.replan import Planner, replan
from ..planning.trajectory import Trajectory
from ..problem import Problem
from ..surface import Surface
from .adaptive_pid import AdaptationSettings, AdaptiveWheelPid
from .base import Controller, ControllerReading, DriverLimits, MpcStats, sanitize_voltage
from .curve_hazard import HazardSettings, curve_hazard_surface
from .estimator import BodyEstimator, EstimatorNoise
from .friction_belief import FrictionBeliefLike
from .nmpc.ocp import Ocp
from .nmpc.settings import NmpcSettings, SolveMode
from .nmpc.tracker import NmpcTracker
from .slip import SlipDetector
from .wheel_model import PoleDesign, WheelModel

FloatArray = NDArray[np.float64]


class Telemetry(IntEnum):
    """The high level's telemetry columns (logged by the simulator as ``ctrl_<name>``)."""

    REF_R = 0  # wheel-speed reference, right (rad/s)
    REF_L = 1  # ... left
    MU_EST = 2  # the belief at the robot's progress (-)
    SLIPPING = 3  # the detector's verdict (0/1)
    S_EST = 4  # the NMPC's progress (m)
    U_EST = 5  # estimated forward speed (m/s)
    V_EST = 6  # estimated lateral speed (m/s)
    KAPPA_R = 7  # detector's slip ratio, right (-)
    KAPPA_L = 8  # ... left
    REPLANS = 9  # re-timings so far
    MU_STD = 10  # the belief's standard deviation at the robot (-), 0 where it has none
    V_CMD = 11  # commanded speed (m/s)
    MU_LEARNED = 12  # the slip evidence's mu where the robot is on it (-), NaN elsewhere


class HighLevelController(Controller):
    """NMPC + adaptive wheel PIDs, with a friction belief (and slip detection when it learns).

    Parameters
    ----------
    problem
        The problem (the nominal robot, path, loads; the floor's nominal mu).
    trajectory
        The initial velocity plan (on the full path).
    period
        Control period of the low level (s).
    horizon
        Time limit of the run (s).
    belief
        What the controller believes of the floor (see :mod:`.friction_belief`).
    detector
        The slip detector feeding a learned belief; None for beliefs that need none.
    planner
        Re-timing of the rest of the path (the optimal planner) for belief changes and fallbacks.
    mode
        NMPC solution mode: real-time iteration (default) or converged.
    settings
        NMPC design values.
    ocp
        A prebuilt OCP for ``settings`` (building takes a fraction of a second).
    name
        Name reported by the simulator.
    hazard
        Caution in the curves ahead (:mod:`.curve_hazard`): once a patch has been met and, unless its
        ``unproven`` is None, from the start (the first plan is re-timed through it); None: none.
    """

    telemetry_names = tuple(m.name.lower() for m in Telemetry)

    def __init__(
        self,
        problem: Problem,
        trajectory: Trajectory,
        period: float,
        horizon: float,
        *,
        belief: FrictionBeliefLike,
        detector: SlipDetector | None = None,
        planner: Planner | None = None,
        mode: SolveMode = SolveMode.RTI,
        settings: NmpcSettings = NmpcSettings(),
        ocp: Ocp | None = None,
        name: str = "combined",
        hazard: HazardSettings | None = None,
    ) -> None:
        self.name = name
        self.hazard = hazard
        self.problem = problem
        self.period = period
        self.horizon = horizon
        self.planner = planner
        self.belief = belief
        self.detector = detector
        self.settings = settings
        robot = problem.robot
        sensors = problem.sensors
        start = problem.path.start
        noise = EstimatorNoise(sensors.pose_noise, sensors.heading_noise, sensors.gyro_noise, sensors.accel_noise)
        self.estimator = BodyEstimator((start.x, start.y, start.heading), period, noise, (problem.v_start, 0.0))
        self._version = belief.version
        self.replans = 0
        self.tracker = NmpcTracker(
            problem, trajectory, settings, mode, fallback=self._retime if planner is not None else None, ocp=ocp
        )
        limits = DriverLimits.of(robot)
        nominal = WheelModel.nominal(robot, robot.mass_properties, period)
        self.wheels = tuple(AdaptiveWheelPid(nominal, PoleDesign(), period, limits, AdaptationSettings()) for _ in range(2))
        self._vmax = limits.voltage_max
        self._s_reached = 0.0
        self._half = 0.5 * robot.track
        self._wheel_trackers = (PathTracker(problem.path, 0.5, 1.0), PathTracker(problem.path, 0.5, 1.0))
        self._wheel_s = [0.0, 0.0]
        self.telemetry = np.zeros(len(Telemetry))
        self._t = 0.0
        self._cautious = False  # whether the plan in force came from the curve hazard (_cautious_plan)
        self._next_lag_check = 0.0
        if planner is not None and hazard is not None and hazard.unproven is not None and belief.estimates:
            # The floor is unproven at the start: the first plan through the curve hazard (not counted as a replan).
            first = self._plan_on_belief(0.0, problem.v_start)
            if first is not None:
                self.tracker.set_plan(first)

    # -- the belief and re-timing ---------------------------------------------
    def _retime(self, s: float, v: float) -> Trajectory | None:
        """The rest of the path re-timed on the belief, at the NMPC's friction margin."""
        if self.planner is None:
            return None
        self.replans += 1
        return self._plan_on_belief(s, v)

    def _plan_on_belief(self, s: float, v: float) -> Trajectory | None:
        assert self.planner is not None
        surface = self.belief.surface()
        worst = self.hazard.mu_hazard(self.belief.worst_seen(), self.problem.surface.mu) if self.hazard is not None else None
        if worst is not None:
            cautious = self._cautious_plan(s, v, surface, worst)
            if cautious is not None:
                self._cautious = True
                return cautious
        plan = replan(self.problem, s, v, self.planner, surface.scaled(self.settings.mu_margin))
        if plan is not None:  # (with no plan the one in force stays, and so does what it was)
            self._cautious = False
        return plan

    def _cautious_plan(self, s: float, v: float, surface: Surface, worst: float) -> Trajectory | None:
        """The most cautious plan through the curve hazard that still ends ``time_reserve`` before the time limit.

        The curves are first capped at ``worst``; when that plan does not fit, the cap is raised towards the prior
        mu (``worst + lam (mu_0 - worst)``, ``lam`` found by bisection in ``grade_steps`` steps: the
        plans' durations fall as ``lam`` grows). None when no capped plan fits, or no curve is capped.
        """
        hazard, planner = self.hazard, self.planner
        assert hazard is not None and planner is not None
        margin = self.settings.mu_margin
        mu_here = self.belief.mu_at(s)
        deadline = self.horizon - hazard.time_reserve - self._t

        def plan_at(mu_cap: float) -> tuple[bool, Trajectory | None]:
            capped = curve_hazard_surface(surface, self.problem.path, s, v, mu_cap, mu_here, hazard)
            if capped is surface:
                return False, None  # no curve to cap: the belief's plan is the plan
            plan = replan(self.problem, s, v, planner, capped.scaled(margin))
            return True, plan if plan is not None and plan.duration <= deadline else None

        capped_any, best = plan_at(worst)
        if best is not None or not capped_any:
            return best
        lo, hi = 0.0, 1.0  # lo does not fit; hi (no cap) is the belief's plan
        for _ in range(hazard.grade_steps):
            lam = 0.5 * (lo + hi)
            capped_any, plan = plan_at(worst + lam * max(0.0, self.problem.surface.mu - worst))
            if not capped_any:
                break  # nothing left to cap at this height; the caps between lo and lam are not tried
            if plan is not None:
                best, hi = plan, lam
            else:
                lo = lam
        return best

    def _regrade_if_late(self, t: float, s: float, u: float) -> None:
        """Re-time the rest of the path when the robot lags a cautious plan into the last ``lag_margin`` before the limit.

        The plan is replaced only by a shorter one (the caution graded against the time left, or none).
        """
        hazard = self.hazard
        assert hazard is not None
        self._next_lag_check = t + hazard.lag_check
        left = self.tracker.plan_time_left
        if hazard.lag_margin is None or self.tracker.at_goal or t + left <= self.horizon - hazard.lag_margin:
            return
        cautious_before = self._cautious
        new = self._plan_on_belief(s, max(u, 0.0))
        if new is not None and new.duration < left:
            self.replans += 1
            self.tracker.set_plan(new)
        else:
            self._cautious = cautious_before

    @property
    def mu_estimate(self) -> float | None:
        """The belief at the robot's position (None for the friction-blind ablation, which estimates nothing)."""
        return self.belief.mu_at(self.tracker.s) if self.belief.estimates else None

    def mpc_stats(self) -> MpcStats:
        """The NMPC's solve statistics for the simulation result."""
        return self.tracker.stats.summary()

    @property
    def finished(self) -> bool:
        """True once the robot has reached the end of the path (the simulator also waits for it to be at rest)."""
        return self.tracker.at_goal or self._t > self.horizon

    def _wheel_progress(self, x: float, y: float, heading: float) -> tuple[float, float]:
        c, sn = math.cos(heading), math.sin(heading)
        h = self._half
        right, left = self._wheel_trackers
        self._wheel_s[0], _ = right.project(x + h * sn, y - h * c, self._wheel_s[0])
        self._wheel_s[1], _ = left.project(x - h * sn, y + h * c, self._wheel_s[1])
        return self._wheel_s[0], self._wheel_s[1]

    def step(self, reading: ControllerReading) -> tuple[float, float]:
        """Voltages (V, right then left) for the next control period."""
        t = reading.t
        self._t = t
        est = self.estimator.update(reading)
        s = self.tracker.s
        self._s_reached = max(self._s_reached, s)
        props = self.problem.mass_properties_at(self._s_reached)
        tel = self.telemetry
        belief = self.belief
        slipping = saturated = False
        # At the goal nothing is left to plan: no evidence is taken there (what the sensors show as a heavy
        # robot settles, the body rocking on the tyres' compliance, would be read as slip and re-time nothing).
        at_goal = self.tracker.at_goal
        if self.detector is not None and not at_goal:
            state = self.detector.update(reading.omega_r, reading.omega_l, est, props, belief.mu_at(s))
            slipping, saturated = state.slipping, state.excess > 1.0
            tel[Telemetry.KAPPA_R], tel[Telemetry.KAPPA_L] = state.kappa_r, state.kappa_l
        else:
            tel[Telemetry.KAPPA_R] = tel[Telemetry.KAPPA_L] = math.nan
        if not at_goal:
            belief.update(s, self._wheel_progress(est.x, est.y, est.heading), slipping, est, props, saturated)
        if belief.version != self._version and self.planner is not None:
            self._version = belief.version
            self.tracker.belief_changed_at = t
            new = self._retime(s, max(est.u, 0.0))
            if new is not None:
                self.tracker.set_plan(new)
        elif self._cautious and t >= self._next_lag_check:
            self._regrade_if_late(t, s, est.u)
        self.tracker.update(t, est, belief.mu_along, props)
        half = 0.5 * self.period
        r_now = self.tracker.wheel_speeds(t - half)
        r_next = self.tracker.wheel_speeds(t + half)
        right, left = self.wheels
        vmax = self._vmax
        v_r = sanitize_voltage(right.step(r_now[0], r_next[0], reading.omega_r), -vmax, vmax)
        v_l = sanitize_voltage(left.step(r_now[1], r_next[1], reading.omega_l), -vmax, vmax)
        s = self.tracker.s
        tel[Telemetry.REF_R], tel[Telemetry.REF_L] = r_now
        tel[Telemetry.MU_EST] = belief.mu_at(s) if belief.estimates else math.nan
        tel[Telemetry.MU_STD] = getattr(belief, "std_at", lambda _: 0.0)(s)
        learned = getattr(belief, "evidence_at", lambda _: None)(s)
        tel[Telemetry.MU_LEARNED] = math.nan if learned is None else learned
        tel[Telemetry.SLIPPING] = float(slipping)
        tel[Telemetry.S_EST], tel[Telemetry.U_EST], tel[Telemetry.V_EST] = s, est.u, est.v
        tel[Telemetry.REPLANS] = self.replans
        tel[Telemetry.V_CMD] = self.tracker.plan.at(t)[0] if self.tracker.plan is not None else 0.0
        return v_r, v_l
