"""The NMPC path follower: from the body estimate to wheel-speed references, with failure handling.

Every ``settings.dt`` seconds the tracker projects the estimated pose onto the
path (progress ``s``, lateral offset ``e``), gives the OCP the path ahead
(:func:`.horizon.path_window`), the speed preference from its velocity plan
(:func:`.horizon.speed_preference`), the friction belief at each stage's
predicted progress and the mass properties with the loads on board, and
solves (RTI by default). Its output is a :class:`WheelPlan`: speed and yaw
rate ramps over the horizon, read by the low level at every control period as
wheel-speed references.

The first solve (and the first after a reset) linearises at a roll-out of the
preference along the path; later ones at the previous solution moved one
stage ahead.

Failure handling (never an unchecked command):

- a failed solve keeps the previous plan (the previous solution, read at the
  current time);
- after ``failures_before_fallback`` consecutive failures the rest of the path
  is re-timed by the fallback planner (the optimal planner at the friction
  belief, given by the caller), the solver is reset, and until the next
  successful solve the low level follows the new plan's wheel speeds;
- with no usable plan at all, the references ramp down to a stop at a_max;
- references are finite and clipped to the motors' no-load speed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ... import tyre_law
from ...body import MassProperties
from ...path_projection import PathTracker
from ...planning.trajectory import Trajectory
from ...problem import Problem
from ...quasistatic import GRAVITY, body_contact_forces
from ..base import MpcStats
from ..estimator import BodyEstimate
from .converged import IpoptSolver, OptiBaseline
from .horizon import path_window, speed_preference
from .ocp import Ocp
from .rti import RtiSolver
from .settings import NmpcSettings, SolveMode
from .solution import OcpSolution

FloatArray = NDArray[np.float64]

#: Command and estimate differing by more than this (m/s, rad/s) restart the NMPC from the estimate.
RESYNC_SPEED, RESYNC_YAW_RATE = 0.5, 0.7
#: Projection window behind / ahead of the last progress (m).
WINDOW_BEHIND, WINDOW_AHEAD = 0.5, 2.0
#: The robot counts as at the goal within this fraction of the problem's goal tolerance of the path's end.
GOAL_FRACTION = 0.8
#: Below this speed (m/s), within this fraction of the goal tolerance of the goal, with the plan ended,
#: the robot holds still.
HOLD_SPEED, HOLD_FRACTION = 0.05, 0.5
#: Progress (m) past the path's end at which the NMPC's overrun penalty starts to rise.
END_OVERRUN = 0.05

#: Friction use at which the slip feedforward stops growing (the brush model's inverse diverges at 1).
SLIP_USE_CAP = 0.95


#: Fallback re-timing: (s, v) -> trajectory on the full path, or None.
Fallback = Callable[[float, float], Trajectory | None]
#: Friction belief along the path: arc lengths (m) -> mu, vectorised.
MuAlong = Callable[[FloatArray], FloatArray]


@dataclass(frozen=True)
class WheelPlan:
    """Speed and yaw rate over time from one plan: piecewise-constant accelerations.

    Attributes
    ----------
    t0 : start time (s)
    dt : stage length (s)
    v, omega : speed (m/s) and yaw rate (rad/s) at the stage starts, shape (K + 1,)
    a, alpha : acceleration (m/s^2) and yaw acceleration (rad/s^2) per stage, shape (K,)
    slip_r, slip_l : the longitudinal slip (-) each wheel needs for the stage's planned forces, shape (K,),
        or None (rolling without slip)
    """

    t0: float
    dt: float
    v: FloatArray
    omega: FloatArray
    a: FloatArray
    alpha: FloatArray
    slip_r: FloatArray | None = None
    slip_l: FloatArray | None = None

    def stage(self, t: float) -> int:
        """The stage that holds time t (s)."""
        tau = min(max(t - self.t0, 0.0), self.dt * len(self.a))
        return min(int(tau // self.dt), len(self.a) - 1)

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
    def from_solution(t0: float, dt: float, sol: OcpSolution, slips: tuple[FloatArray, FloatArray] | None = None) -> WheelPlan:
        """The plan of an NMPC solution (with the wheels' slips for its forces, if given)."""
        assert sol.x is not None and sol.u is not None
        slip_r, slip_l = slips if slips is not None else (None, None)
        return WheelPlan(t0, dt, sol.x[:, 3].copy(), sol.x[:, 4].copy(), sol.u[:, 0].copy(), sol.u[:, 1].copy(), slip_r, slip_l)

    @staticmethod
    def from_trajectory(t0: float, dt: float, trajectory: Trajectory, t_traj: float, stages: int) -> WheelPlan:
        """Follow a trajectory open loop from its time ``t_traj`` for ``stages`` stages."""
        smp = trajectory.at_time(t_traj + dt * np.arange(stages + 1))
        return WheelPlan(t0, dt, smp.v, smp.omega, np.diff(smp.v) / dt, np.diff(smp.omega) / dt)

    @staticmethod
    def stop(t0: float, v: float, omega: float, a_max: float, alpha_max: float, dt: float, stages: int) -> WheelPlan:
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

    def summary(self) -> MpcStats:
        """The record a simulation result carries (solve times summarised in ms)."""
        ms = np.asarray(self.solve_ms) if self.solve_ms else np.zeros(1)
        return MpcStats(
            solves=self.solves,
            median_ms=float(np.median(ms)),
            p95_ms=float(np.percentile(ms, 95)),
            max_ms=float(np.max(ms)),
            failures=self.failures,
            fallbacks=self.fallbacks,
        )


class NmpcTracker:
    """Path following by NMPC, re-solved every ``settings.dt`` seconds.

    Parameters
    ----------
    problem
        The problem (robot, limits, path).
    plan
        The velocity plan whose speeds are the preference (on the problem's full path).
    settings
        NMPC settings.
    mode
        RTI (default), converged (ipopt) or the Opti baseline.
    fallback
        Re-timing of the rest of the path from (s, v) for repeated failures.
    ocp
        A prebuilt OCP for these settings (default: :meth:`Ocp.shared`, built once per process).
    time_budget_ms
        Wall-time budget of one solve; a later solve counts as failed. None (the
        default, and in simulations) keeps runs deterministic.
    """

    def __init__(
        self,
        problem: Problem,
        plan: Trajectory,
        settings: NmpcSettings = NmpcSettings(),
        mode: SolveMode = SolveMode.RTI,
        fallback: Fallback | None = None,
        ocp: Ocp | None = None,
        time_budget_ms: float | None = None,
    ) -> None:
        self.problem = problem
        self.settings = settings
        self.mode = mode
        self.ocp = ocp or Ocp.shared(problem.robot, problem.limits, settings)
        mode = SolveMode(mode)
        self.solver: RtiSolver | IpoptSolver | OptiBaseline = (
            RtiSolver(self.ocp, settings.qp_solver) if mode is SolveMode.RTI
            else IpoptSolver(self.ocp) if mode is SolveMode.CONVERGED
            else OptiBaseline(self.ocp)
        )
        self.fallback = fallback
        self.time_budget_ms = time_budget_ms
        self.plan_trajectory = plan
        self.stats = TrackerStats()
        self.s = float(plan.s0[0])
        self.lateral = 0.0
        self.t_next = -math.inf
        self.belief_changed_at: float | None = None  # when the friction belief last changed (s); None: never
        self._holding = False  # a stop at the goal is in force
        self.plan: WheelPlan | None = None
        self.last: OcpSolution | None = None
        self._u_prev = np.zeros(2)
        self._consecutive = 0
        self._warm = False
        self._open_loop: tuple[float, Trajectory] | None = None
        robot = problem.robot
        self._wheel_max = 0.98 * robot.motor.no_load_speed
        self._path = PathTracker(problem.path, WINDOW_BEHIND, WINDOW_AHEAD)
        self._end = problem.path.end
        self._p = np.zeros(self.ocp.np)
        # Stop at the path's end (the penalty rises from END_OVERRUN past it), unless the path ends at speed.
        self._s_end = problem.path.length + END_OVERRUN if problem.v_end <= 0 else problem.path.length + 1e3
        lim = problem.limits
        self._look_ahead = max(lim.v_max, 0.5) * settings.horizon * settings.dt * 1.3 + 0.3

    def set_plan(self, plan: Trajectory) -> None:
        """Prefer the speeds of a new velocity plan (e.g. re-timed at a new friction belief) from now on."""
        self.plan_trajectory = plan
        self._open_loop = None
        self.t_next = -math.inf  # solve at once

    @property
    def plan_distance_left(self) -> float:
        """Arc length (m) the velocity plan still has ahead of the robot's progress (0 past its end)."""
        traj = self.plan_trajectory
        return max(float(traj.segment_end_s[-1]) - self.s, 0.0)

    @property
    def plan_time_left(self) -> float:
        """Time (s) the velocity plan still has from the robot's progress to its end."""
        traj = self.plan_trajectory
        return float(traj.duration - traj.time_at_s(self.s))

    def update(self, t: float, est: BodyEstimate, mu_along: MuAlong, props: MassProperties, resync: bool = False) -> None:
        """Solve if one is due at time ``t`` (s).

        The initial state is the estimated pose with the *commanded* speed and
        yaw rate (the previous plan read at t): the low level tracks those, and
        starting each solve from the measured ones would hide the low level's lag
        and stall every ramp. ``resync`` or a large mismatch starts from the
        estimated speed and yaw rate instead.

        Parameters
        ----------
        est
            The body estimate now.
        mu_along
            Friction belief at arc lengths (m), vectorised.
        props
            Mass properties with the loads on board.
        resync
            Start from the estimated velocities instead of the commanded ones.
        """
        if t + 1e-12 < self.t_next:
            return
        cfg = self.settings
        self.t_next = t + cfg.dt
        path = self.problem.path
        s, lateral = self._project(est.x, est.y)
        self.s, self.lateral = s, lateral
        if self.plan is None:
            v0, w0 = est.u, est.r
        else:
            v0, w0 = self.plan.at(t)
            if resync or abs(v0 - est.u) > RESYNC_SPEED or abs(w0 - est.r) > RESYNC_YAW_RATE:
                v0, w0 = est.u, est.r
                self.stats.resyncs += 1
        tol = self.problem.sim.goal_tolerance
        distance = math.hypot(est.x - self._end.x, est.y - self._end.y)
        # Near the goal: well inside the tolerance or, inside most of it, off only to the side, which moving
        # along the path cannot mend (the NMPC would shuffle back and forth at the goal until the time limit).
        near = distance <= HOLD_FRACTION * tol or (distance <= GOAL_FRACTION * tol and abs(s - path.length) <= HOLD_FRACTION * tol)
        settled = abs(est.u) < HOLD_SPEED and near
        if settled and self.problem.v_end <= 0 and self.plan_distance_left <= HOLD_FRACTION * tol:
            # The plan (nearly) has ended and the robot is at the goal, nearly at rest: hold still (turning on
            # the spot to fix the heading would only keep it from coming to rest). Judged by the distance the
            # plan has left, not its time: the last millimetres of a plan that ends at rest take a while.
            # The stop is issued once and kept: issued again from each new estimate, it would restart from a
            # motion the wheels have not yet shed and never reach rest (a heavy robot turning in place).
            if not self._holding:
                self._stop(t, est)
                self._holding = True
            return
        self._holding = False
        h_path = float(path.at(min(s, path.length)).heading)
        heading = est.heading + 2.0 * math.pi * round((h_path - est.heading) / (2.0 * math.pi))
        x0 = np.array([s, lateral, heading, v0, w0, *self._u_prev])
        pref = speed_preference(self.plan_trajectory, s, cfg.horizon, cfg.dt)
        window = path_window(path, s, self._look_ahead)
        last = self.solver.last_z if self._warm else None
        guess = self.ocp.shifted(last) if last is not None else self._guess(x0, pref.s, pref.v, pref.a, pref.alpha)
        s_stages = guess[self.ocp.ix[:-1, 0]]
        mu = np.asarray(mu_along(s_stages), dtype=float)
        # The stages before belief_stage ask for the force that holds the path (see NmpcSettings.belief_stage).
        mu_plan = mu.copy()
        k_near = cfg.belief_stage
        if self.belief_changed_at is not None and t - self.belief_changed_at > cfg.belief_stage_hold:
            k_near = 0  # the belief has stood long enough for the plan to have taken it in (NmpcSettings.belief_stage_hold)
        mu_plan[:k_near] = np.maximum(mu_plan[:k_near], self.problem.surface.mu)
        p = self.ocp.layout.pack(
            {
                "mu": mu_plan,
                "mass": (props.mass, *props.cog, props.yaw_inertia),
                "path": window.path,
                "junction_s": window.junction_s,
                "junction_dkappa": window.junction_dkappa,
                "v_pref": np.maximum(pref.v, 0.0),
                "omega_pref": pref.omega,
                "s_pref": pref.s,
                "lag_weight": np.sqrt(np.where(pref.ended & (self._s_end <= path.length + 1.0), cfg.q_goal, cfg.q_lag)),
                "a_pref": pref.a,
                "alpha_pref": pref.alpha,
                "s_end": self._s_end,
            },
            out=self._p,
        )
        sol = self.solver.solve(p, x0, guess, self._v_min(s))
        self.last = sol
        self.stats.solves += 1
        self.stats.solve_ms.append(sol.solve_ms)
        late = self.time_budget_ms is not None and sol.solve_ms > self.time_budget_ms
        if sol.ok and sol.x is not None and sol.u is not None and not late and np.all(np.isfinite(sol.x)) and np.all(np.isfinite(sol.u)):
            slips = self._slips(sol, mu, props) if cfg.slip_compensation else None
            self.plan = WheelPlan.from_solution(t, cfg.dt, sol, slips)
            self._u_prev = sol.u[0, :2].copy()
            self._consecutive = 0
            self._warm = True
            self._open_loop = None
            return
        self.stats.failures += 1
        self._consecutive += 1
        if self._consecutive >= cfg.failures_before_fallback:
            self._fall_back(t, est)
        elif self.plan is None or t >= self.plan.t_end:
            self._stop(t, est)

    def _v_min(self, s: float) -> float | None:
        """The lowest speed of this solve at progress ``s``: ``-v_reverse`` once the robot is :meth:`past_goal`
        (it backs up along the end's tangent, a straight line); None (the settings' ``v_min``) otherwise. Back
        within the tolerance while still reversing faster than ``v_min``, :meth:`.ocp.Ocp.bounds` brings the
        speed back to it at ``a_max``."""
        return -self.settings.v_reverse if self.past_goal(s) else None

    def past_goal(self, s: float) -> bool:
        """Whether progress ``s`` (m) has slid past the goal of a path that ends at rest by more than most of
        the goal tolerance: not done (:attr:`at_goal`), and backing up."""
        tol = GOAL_FRACTION * self.problem.sim.goal_tolerance
        return self.problem.v_end <= 0 and s > self.problem.path.length + tol

    def _slips(self, sol: OcpSolution, mu: FloatArray, props: MassProperties) -> tuple[FloatArray, FloatArray]:
        """The longitudinal slip each wheel needs for each stage's planned forces (brush model, at the belief).

        Feedforward: a tyre delivers force only through slip, so wheels that roll at the kinematic speeds
        brake and drive less, and turn the robot less, than planned; near the friction limit the slip is
        several per cent. The planned forces are the quasi-static ones of the stage's motion, the lateral
        one split as the solution's ``eta``; the use is capped at :data:`SLIP_USE_CAP`.
        """
        assert sol.x is not None and sol.u is not None
        robot = self.problem.robot
        x, u = sol.x[:-1], sol.u
        f = body_contact_forces(robot, props.mass, props.cog, props.yaw_inertia, x[:, 3], x[:, 4], u[:, 0], u[:, 1])
        fy_r = u[:, 2] * props.mass * GRAVITY
        k = robot.tyre.slip_stiffness
        mu = np.maximum(mu, 1e-3)
        sx_r = tyre_law.slip_for_force(f.fx_r, fy_r, f.n_r, mu, k, SLIP_USE_CAP)[0]
        sx_l = tyre_law.slip_for_force(f.fx_l, f.fy - fy_r, f.n_l, mu, k, SLIP_USE_CAP)[0]
        return sx_r, sx_l

    def _project(self, x: float, y: float) -> tuple[float, float]:
        """(s, e) of a point: the path's projection, continued along the end's tangent past the end.

        The OCP's path continues straight (with its last curvature) past the end,
        so a robot that overshoots the goal is behind it on that continuation, not
        beside the end point.
        """
        s, lateral = self._path.project(x, y, self.s)
        length = self.problem.path.length
        if s >= length - 1e-9:
            end = self._end
            dx, dy = x - end.x, y - end.y
            c, sn = math.cos(end.heading), math.sin(end.heading)
            along = c * dx + sn * dy
            if along > 0.0:
                return length + along, -sn * dx + c * dy
        return s, lateral

    def _guess(self, x0: FloatArray, s_pref: FloatArray, v: FloatArray, a: FloatArray, alpha: FloatArray) -> FloatArray:
        """A roll-out of the preference along the path: on it, at the plan's speeds, from the measured state."""
        path = self.problem.path
        ocp = self.ocp
        s = x0[0] + np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * self.settings.dt)])
        s = np.minimum(s, path.length)
        pts = path.at(s)
        kappa = path.curvatures[path.section_index(s)]
        heading = pts.heading + (x0[2] - float(pts.heading[0]))
        a_prev = np.concatenate([[x0[5]], a])
        alpha_prev = np.concatenate([[x0[6]], alpha])
        x = np.column_stack([s, np.full(len(s), x0[1]), heading, v, v * kappa, a_prev, alpha_prev])
        x[0] = x0
        eta = 0.5 * v[:-1] ** 2 * kappa[:-1] / GRAVITY
        u = np.column_stack([a, alpha, eta, np.zeros(len(a))])
        return ocp.pack(x, u)

    def _fall_back(self, t: float, est: BodyEstimate) -> None:
        self.stats.fallbacks += 1
        self._consecutive = 0
        self.solver.reset()
        self._warm = False
        new = self.fallback(self.s, max(est.u, 0.0)) if self.fallback is not None else None
        if new is None:
            self._stop(t, est)
            return
        self.plan_trajectory = new
        self.plan = WheelPlan.from_trajectory(t, self.settings.dt, new, 0.0, self.settings.horizon)

    def _stop(self, t: float, est: BodyEstimate) -> None:
        """Brake to rest at the limits from the estimated motion."""
        self.stats.stops += 1
        lim = self.problem.limits
        self.plan = WheelPlan.stop(t, est.u, est.r, lim.a_max, lim.alpha_max, self.settings.dt, self.settings.horizon)

    def wheel_speeds(self, t: float) -> tuple[float, float]:
        """Wheel angular velocity references (rad/s) at time t: finite and within the motors' reach."""
        if self.plan is None:
            return 0.0, 0.0
        plan = self.plan
        v, omega = plan.at(t)
        robot = self.problem.robot
        half = 0.5 * robot.track
        ur, ul = v + omega * half, v - omega * half
        if plan.slip_r is not None and plan.slip_l is not None:
            k = plan.stage(t)
            ur, ul = float(tyre_law.rim_speed(ur, plan.slip_r[k])), float(tyre_law.rim_speed(ul, plan.slip_l[k]))
        wr = ur / robot.wheel_radius
        wl = ul / robot.wheel_radius
        lim = self._wheel_max
        wr = min(max(wr, -lim), lim) if math.isfinite(wr) else 0.0
        wl = min(max(wl, -lim), lim) if math.isfinite(wl) else 0.0
        return wr, wl

    @property
    def at_goal(self) -> bool:
        """The progress has reached the end of the path (within most of the goal tolerance) and, on a path
        that ends at rest, not overshot it by more than that.

        A robot that has slid past the goal (a patch on the last metres of the approach: no floor to stop
        on) is not done: the NMPC brings it back (its goal and overrun weights pull the progress back to
        the end, ``v_reverse`` lets it reverse: :meth:`past_goal`), and the friction evidence goes on meanwhile.
        """
        tol = GOAL_FRACTION * self.problem.sim.goal_tolerance
        return self.s >= self.problem.path.length - tol and not self.past_goal(self.s)
