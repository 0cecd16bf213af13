"""The NMPC path tracker: from the body estimate to wheel-speed references, with failure handling.

Every ``settings.dt`` seconds the tracker takes the horizon reference from its
trajectory (by progress, :mod:`.reference`), passes the friction estimate at
each stage's arc length and the mass properties with the loads on board, and
solves (RTI by default). Its output is a :class:`WheelPlan`: speed and yaw rate
ramps over the horizon, read by the low level at every control period as
wheel-speed references.

Failure handling (never an unchecked command):

- a failed solve keeps the previous plan, which is the previous solution
  shifted in time (the low level reads it at the current time);
- after ``failures_before_fallback`` consecutive failures the rest of the path
  is re-timed by the fallback planner (the optimal planner at the friction
  estimate, given by the caller), the solver is reset, and until the next
  successful solve the low level follows the new trajectory's wheel speeds;
- with no usable plan at all, the references ramp down to a stop at a_max;
- references are finite and clipped to the motors' no-load speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from ...body import MassProperties
from ...planning.trajectory import Trajectory
from ...problem import Problem
from ..estimator import BodyEstimate
from .converged import IpoptSolver, OptiBaseline
from .ocp import Ocp, OcpParams, mass_vector
from .reference import horizon_reference
from .rti import RtiSolver
from .settings import NmpcSettings, SolveMode
from .solution import OcpSolution

FloatArray = NDArray[np.float64]

#: Command and estimate differing by more than this (m/s, rad/s) restart the NMPC from the estimate.
RESYNC_SPEED, RESYNC_YAW_RATE = 0.5, 0.7

#: Fallback re-timing: (s, v) -> trajectory on the full path, or None.
Fallback = Callable[[float, float], Trajectory | None]


@dataclass(frozen=True)
class WheelPlan:
    """Speed and yaw rate over time from one plan: piecewise-constant accelerations.

    Attributes
    ----------
    t0 : start time (s)
    dt : stage length (s)
    v, omega : speed (m/s) and yaw rate (rad/s) at the stage starts, shape (K + 1,)
    a, alpha : acceleration (m/s^2) and yaw acceleration (rad/s^2) per stage, shape (K,)
    """

    t0: float
    dt: float
    v: FloatArray
    omega: FloatArray
    a: FloatArray
    alpha: FloatArray

    def at(self, t: float) -> tuple[float, float]:
        """(v, omega) at time t (s); before the start the start values, past the end the end values."""
        tau = min(max(t - self.t0, 0.0), self.dt * len(self.a))
        k = min(int(tau // self.dt), len(self.a) - 1)
        d = tau - k * self.dt
        return float(self.v[k] + self.a[k] * d), float(self.omega[k] + self.alpha[k] * d)

    @property
    def t_end(self) -> float:
        """End time (s)."""
        return self.t0 + self.dt * len(self.a)

    @staticmethod
    def from_solution(t0: float, dt: float, sol: OcpSolution) -> "WheelPlan":
        """The plan of an NMPC solution."""
        assert sol.x is not None and sol.u is not None
        return WheelPlan(t0, dt, sol.x[:, 3].copy(), sol.x[:, 4].copy(), sol.u[:, 0].copy(), sol.u[:, 1].copy())

    @staticmethod
    def from_trajectory(t0: float, dt: float, trajectory: Trajectory, t_traj: float, stages: int) -> "WheelPlan":
        """Follow a trajectory open loop from its time ``t_traj`` for ``stages`` stages."""
        smp = trajectory.at_time(t_traj + dt * np.arange(stages + 1))
        return WheelPlan(t0, dt, smp.v, smp.omega, np.diff(smp.v) / dt, np.diff(smp.omega) / dt)

    @staticmethod
    def stop(t0: float, v: float, omega: float, a_max: float, alpha_max: float, dt: float, stages: int) -> "WheelPlan":
        """Brake to rest at the limits from (v, omega)."""
        t = dt * np.arange(stages + 1)
        vs = np.sign(v) * np.maximum(abs(v) - a_max * t, 0.0)
        ws = np.sign(omega) * np.maximum(abs(omega) - alpha_max * t, 0.0)
        return WheelPlan(t0, dt, vs, ws, np.diff(vs) / dt, np.diff(ws) / dt)


@dataclass
class TrackerStats:
    """Counters and timings of the tracker (for the ``mpc`` block of ``simulate --json``)."""

    solves: int = 0
    failures: int = 0
    fallbacks: int = 0
    stops: int = 0
    resyncs: int = 0
    solve_ms: list[float] = field(default_factory=list)

    def summary(self) -> dict[str, float | int]:
        """``solves``, ``median_ms``, ``p95_ms``, ``max_ms``, ``failures``, ``fallbacks``."""
        ms = np.asarray(self.solve_ms) if self.solve_ms else np.zeros(1)
        return {
            "solves": self.solves,
            "median_ms": float(np.median(ms)),
            "p95_ms": float(np.percentile(ms, 95)),
            "max_ms": float(np.max(ms)),
            "failures": self.failures,
            "fallbacks": self.fallbacks,
        }


class NmpcTracker:
    """Path tracking by NMPC, re-solved every ``settings.dt`` seconds.

    Parameters
    ----------
    problem
        The problem (robot, limits, path).
    reference
        The trajectory to follow (on the problem's full path).
    settings
        NMPC settings.
    mode
        RTI (default), converged (ipopt) or the Opti baseline.
    fallback
        Re-timing of the rest of the path from (s, v) for repeated failures.
    ocp
        A prebuilt OCP for these settings (building one takes a fraction of a second).
    time_budget_ms
        Wall-time budget of one solve; a later solve counts as failed. None (the
        default, and in simulations) keeps runs deterministic.
    """

    def __init__(
        self,
        problem: Problem,
        reference: Trajectory,
        settings: NmpcSettings = NmpcSettings(),
        mode: SolveMode = SolveMode.RTI,
        fallback: Fallback | None = None,
        ocp: Ocp | None = None,
        time_budget_ms: float | None = None,
    ) -> None:
        self.problem = problem
        self.settings = settings
        self.mode = mode
        self.ocp = ocp or Ocp(problem.robot, problem.limits, settings)
        solvers = {SolveMode.RTI: RtiSolver, SolveMode.CONVERGED: IpoptSolver, SolveMode.OPTI: OptiBaseline}
        self.solver = solvers[SolveMode(mode)](self.ocp)
        self.fallback = fallback
        self.time_budget_ms = time_budget_ms
        self.reference = reference
        self.reference_start = 0.0
        self.stats = TrackerStats()
        self.s = float(reference.s0[0])
        self.lateral = 0.0
        self.t_next = -math.inf
        self.plan: WheelPlan | None = None
        self._u_prev = np.zeros(2)
        self._consecutive = 0
        robot = problem.robot
        self._wheel_max = 0.98 * robot.motor.no_load_speed

    def set_reference(self, trajectory: Trajectory, t: float) -> None:
        """Follow a new trajectory (e.g. replanned at a new friction estimate), starting at time ``t`` (s)."""
        self.reference = trajectory
        self.reference_start = t
        self.t_next = -math.inf  # solve at once

    @property
    def reference_end(self) -> float:
        """Time (s) at which the current reference ends, on the controller's clock."""
        return self.reference_start + self.reference.duration

    def update(
        self,
        t: float,
        est: BodyEstimate,
        mu_at: Callable[[FloatArray], FloatArray],
        props: MassProperties,
        resync: bool = False,
    ) -> None:
        """Solve if one is due at time ``t`` (s).

        The initial state is the estimated pose with the *commanded* speed and
        yaw rate (the previous plan read at t): the low level tracks those, and
        starting each solve from the measured ones would hide the low level's lag
        and stall every ramp. ``resync`` (e.g. while the wheels slip: then the
        command is not what the body does) or a large mismatch starts from the
        estimated speed and yaw rate instead.

        Parameters
        ----------
        est
            The body estimate now.
        mu_at
            Friction estimate at arc lengths (m), vectorised.
        props
            Mass properties with the loads on board.
        resync
            Start from the estimated velocities instead of the commanded ones.
        """
        if t + 1e-12 < self.t_next:
            return
        self.t_next = t + self.settings.dt
        cfg = self.settings
        pose = np.array([est.x, est.y, est.heading])
        ref = horizon_reference(self.reference, pose, self.s, cfg.horizon, cfg.dt)
        self.s, self.lateral = ref.s, ref.lateral
        if self.plan is None:
            v0, w0 = est.u, est.r
        else:
            v0, w0 = self.plan.at(t)
            if resync or abs(v0 - est.u) > RESYNC_SPEED or abs(w0 - est.r) > RESYNC_YAW_RATE:
                v0, w0 = est.u, est.r
                self.stats.resyncs += 1
        x0 = np.array([est.x, est.y, est.heading, v0, w0])
        mu = np.asarray(mu_at(ref.s_stages[:-1]), dtype=float)
        params = OcpParams(
            x0, self._u_prev, mu, mass_vector(props.mass, props.cog, props.yaw_inertia), ref.x, ref.u, ref.kappa
        )
        sol = self.solver.solve(params)
        self.stats.solves += 1
        self.stats.solve_ms.append(sol.solve_ms)
        late = self.time_budget_ms is not None and sol.solve_ms > self.time_budget_ms
        if sol.ok and not late and np.all(np.isfinite(sol.x)) and np.all(np.isfinite(sol.u)):
            self.plan = WheelPlan.from_solution(t, cfg.dt, sol)
            self._u_prev = sol.u[0].copy()
            self._consecutive = 0
            return
        self.stats.failures += 1
        self._consecutive += 1
        if self._consecutive >= cfg.failures_before_fallback:
            self._fall_back(t, est, ref.t)
        elif self.plan is None or t >= self.plan.t_end:
            self._stop(t, est)

    def _fall_back(self, t: float, est: BodyEstimate, t_ref: float) -> None:
        self.stats.fallbacks += 1
        self._consecutive = 0
        self.solver.reset()
        new = self.fallback(self.s, max(est.u, 0.0)) if self.fallback is not None else None
        if new is None:
            self._stop(t, est)
            return
        self.reference, self.reference_start = new, t
        self.plan = WheelPlan.from_trajectory(t, self.settings.dt, new, 0.0, self.settings.horizon)

    def _stop(self, t: float, est: BodyEstimate) -> None:
        self.stats.stops += 1
        lim = self.problem.limits
        self.plan = WheelPlan.stop(t, est.u, est.r, lim.a_max, lim.alpha_max, self.settings.dt, self.settings.horizon)

    def wheel_speeds(self, t: float) -> tuple[float, float]:
        """Wheel angular velocity references (rad/s) at time t: finite and within the motors' reach."""
        if self.plan is None:
            return 0.0, 0.0
        v, omega = self.plan.at(t)
        robot = self.problem.robot
        half = 0.5 * robot.track
        wr = (v + omega * half) / robot.wheel_radius
        wl = (v - omega * half) / robot.wheel_radius
        lim = self._wheel_max
        wr = min(max(wr, -lim), lim) if math.isfinite(wr) else 0.0
        wl = min(max(wl, -lim), lim) if math.isfinite(wl) else 0.0
        return wr, wl

    @property
    def at_goal(self) -> bool:
        """The progress has reached the end of the path."""
        return self.s >= self.problem.path.length - 1e-3
