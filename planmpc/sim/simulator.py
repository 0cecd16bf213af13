"""The closed loop: plant, sensors, controller, friction and loads, and the log.

One loop iteration per control period T (``[sim] control_period``):

1. Project the reference point (driven-axle midpoint) and both driven-wheel
   contacts onto the nominal path, each in a window around its previous
   projection (:class:`~.tracker.PathTracker`). The reference point's
   distance is the displacement error.
2. Friction: mu under each wheel from the surface at its projection. It is
   sampled once per period and held over it (at 2 m/s a patch edge is thus
   resolved to 2 cm).
3. Loads: when the largest arc length reached so far passes a load's at_s
   (or until_s), the plant's mass, CoG and yaw inertia change to
   ``problem.mass_properties_at(s)``. A load put on arrives at rest and the
   robot's velocity drops by momentum conservation
   (:mod:`planmpc.dynamics.loads`), or, with ``[sim] load_pickup =
   "moving"``, it arrives with the robot's velocity; a load taken off leaves
   with the robot's velocity.
4. Sensors read the plant state at the sampling instant; the controller
   computes the voltages for the next period (no computation delay); the
   simulator clips them to the supply and replaces non-finite values by 0.
5. The plant integrates one period with the voltages held (compiled RK4).

The plant starts rolling at the path's ``v_start`` (wheels at the rolling
speeds, no slip yet). A run ends when the controller has finished its
reference and the robot is at rest (completed if within ``goal_tolerance`` of
the goal); on a path that ends at speed (``v_end > 0``), when the reference
point's projection reaches the end of the path (completed likewise), when the robot
gets farther than ``lost_distance`` from the path (lost), at the time limit
(the reference's duration plus ``time_margin``: timeout), or when the plant
leaves its range (diverged). None of these raises: the status says it.
"""

from __future__ import annotations

import math
import time as clock
from collections.abc import Callable, Mapping

import numpy as np

from ..body import load_events
from ..control.base import sanitize_voltage
from ..control.registry import build_controller, default_plan
from ..dynamics.loads import pickup_velocity
from ..dynamics.model import NX, NY, OUTPUT_NAMES, STATE_NAMES, Output, State
from ..dynamics.params import PlantParams
from ..dynamics.plant import Plant, PlantDiverged, rolling_state
from ..path_projection import PathTracker
from ..planning.result import VelocityPlan
from ..problem import Problem
from ..surface import SurfaceLookup
from .patch_estimates import patch_estimates
from .result import SimLog, SimResult, SimStatus
from .sensors import Sensors

#: Friction use (|F| / mu N) at which a driven wheel counts as slipping ...
SLIP_ENTER = 0.95
#: ... and below which it stops slipping (hysteresis against chatter).
SLIP_LEAVE = 0.9
#: A path that ends at speed (v_end > 0) ends this far (m) before its end, where the projection arrives.
END_TOLERANCE = 1e-3
#: At rest: |u|, |v| below this (m/s) ...
REST_SPEED = 0.01
#: ... and |r| below this (rad/s).
REST_YAW_RATE = 0.02

_USE_R, _USE_L = int(Output.USE_R), int(Output.USE_L)

#: Columns logged besides the plant state and outputs.
EXTRA_COLUMNS = (
    "t",
    "s_ref",
    "x_ref",
    "y_ref",
    "ref_omega_r",
    "ref_omega_l",
    "s",
    "lateral",
    "error",
    "mu",
    "mu_r",
    "mu_l",
    "cmd_r",
    "cmd_l",
    "meas_omega_r",
    "meas_omega_l",
    "mass",
    "slipping",
)


class NoPlan(RuntimeError):
    """The problem has no velocity plan to follow (the planner's status and message say why)."""


def simulate(
    problem: Problem,
    controller: str = "combined",
    seed: int = 0,
    plan: VelocityPlan | None = None,
    *,
    compile: bool = True,
    max_step: float | None = None,
    progress: Callable[[float, float], None] | None = None,
    controller_options: Mapping[str, object] | None = None,
) -> SimResult:
    """Run one closed loop.

    Parameters
    ----------
    problem
        Robot, path, surface, loads, simulation and sensor settings.
    controller
        A name of :data:`planmpc.control.registry.CONTROLLER_NAMES`; default
        ``"combined"``, as ``planmpc simulate`` (the documented entry point is
        :func:`planmpc.simulate`).
    seed
        Seed of the sensor noise.
    plan
        The trajectory to follow (default: :func:`~planmpc.control.registry.default_plan`:
        the heuristic profile for the low level, as in the paper).
    compile
        Compile the plant to C (cached); False runs it uncompiled.
    max_step
        Override of ``problem.sim.max_step`` (s), e.g. for convergence studies.
    progress
        Called as ``progress(t, t_limit)`` every 10 simulated seconds.
    controller_options
        Passed to the controller's builder (e.g. ``{"nmpc_mode": "converged"}``).

    Raises
    ------
    NoPlan
        When the planner finds no trajectory.
    ValueError
        For an unknown controller name.
    """
    wall0 = clock.perf_counter()
    plan = plan if plan is not None else default_plan(controller, problem)
    if not plan.ok or plan.trajectory is None:
        raise NoPlan(f"{plan.status.value}: {plan.message}")
    traj = plan.trajectory
    cfg = problem.sim
    period = cfg.control_period
    horizon = traj.duration + cfg.time_margin
    steps = int(math.ceil(horizon / period - 1e-9))
    ctrl = build_controller(controller, problem, traj, period, horizon, **(controller_options or {}))
    path = problem.path
    start = path.start
    robot = problem.robot
    params = PlantParams.from_robot(robot, problem.mass_properties_at(0.0), problem.surface.mu_at_s(0.0).item())
    v0 = problem.v_start
    initial = rolling_state(start.x, start.y, start.heading, v0, v0 * float(path.curvatures[0]), robot)
    plant = Plant(params, initial, period, max_step or cfg.max_step, compile=compile)
    sensors = Sensors(problem.sensors, period, seed, plant.state)
    tracker = PathTracker(path, cfg.window, cfg.window)
    mu_at = SurfaceLookup(problem.surface)
    half = 0.5 * robot.track
    vmax = robot.motor.voltage_max
    events = [s for s in load_events(problem.loads)]
    next_event = 0
    ref = traj.at_time(np.arange(steps + 1) * period)

    telemetry = ctrl.telemetry
    tel_names = tuple(f"ctrl_{n}" for n in ctrl.telemetry_names)
    log_state = np.zeros((steps + 1, NX))
    log_out = np.zeros((steps + 1, NY))
    extra_rows: list[float] = []
    extra = extra_rows.extend
    log_tel = np.zeros((steps + 1, len(tel_names)))

    s_hint = s_r = s_l = 0.0
    s_reached = 0.0
    slipping = False
    slip_events = 0
    slip_steps = 0
    status = SimStatus.TIMEOUT
    message = f"not at rest in the goal by t = {horizon:.2f} s"
    k = 0
    mass = params.mass
    uniform = not problem.surface.patches
    mu_r = mu_l = problem.surface.mu
    state, outputs = plant.state, plant.outputs
    ref_s, ref_x, ref_y, ref_wr, ref_wl = (a.tolist() for a in (ref.s, ref.x, ref.y, ref.omega_r, ref.omega_l))
    lost, step_limit = cfg.lost_distance, steps
    # A path that ends at speed ends when the reference point's projection reaches its end.
    end_at_speed = problem.v_end > 0
    s_end = path.length - END_TOLERANCE
    for k in range(steps + 1):
        t = k * period
        x, y, psi, u, v, r = state[:6].tolist()
        s_hint, lateral = tracker.project(x, y, s_hint)
        if uniform:
            s_r = s_l = s_hint
        else:
            c, sn = math.cos(psi), math.sin(psi)
            s_r, _ = tracker.project(x + half * sn, y - half * c, s_r)
            s_l, _ = tracker.project(x - half * sn, y + half * c, s_l)
            mu_r, mu_l = mu_at(s_r), mu_at(s_l)
            plant.set_mu(mu_r, mu_l)
        if s_hint > s_reached:
            s_before, s_reached = s_reached, s_hint
            if next_event < len(events) and s_reached >= events[next_event]:
                while next_event < len(events) and s_reached >= events[next_event]:
                    next_event += 1
                before = problem.mass_properties_at(s_before)
                props = problem.mass_properties_at(s_reached)
                added = [ld for ld in problem.loads if ld.active(s_reached) and not ld.active(s_before)]
                if added and cfg.load_pickup == "at_rest":
                    new = pickup_velocity(u, v, r, before, added)
                    state[State.U], state[State.V], state[State.R] = new
                plant.set_mass_properties(props)
                plant.refresh()
                mass = props.mass
        use = max(outputs[_USE_R], outputs[_USE_L])
        if slipping:
            slipping = use >= SLIP_LEAVE
        elif use >= SLIP_ENTER:
            slipping = True
            slip_events += 1
        slip_steps += slipping
        error = abs(lateral)

        reading = sensors.read(t, state, outputs)
        v_r, v_l = ctrl.step(reading)
        if not -vmax <= v_r <= vmax:  # also catches NaN
            v_r = sanitize_voltage(float(v_r), -vmax, vmax)
        if not -vmax <= v_l <= vmax:
            v_l = sanitize_voltage(float(v_l), -vmax, vmax)

        log_state[k] = state
        log_out[k] = outputs
        log_tel[k] = telemetry
        extra((
            t,
            ref_s[k],
            ref_x[k],
            ref_y[k],
            ref_wr[k],
            ref_wl[k],
            s_hint,
            lateral,
            error,
            0.5 * (mu_r + mu_l),
            mu_r,
            mu_l,
            v_r,
            v_l,
            reading.omega_r,
            reading.omega_l,
            mass,
            slipping,
        ))
        if progress is not None and k % 1000 == 0 and k > 0:
            progress(t, horizon)
        if error > lost:
            status, message = SimStatus.LOST, f"{error:.3f} m from the path at t = {t:.2f} s (s = {s_hint:.2f} m)"
            break
        if end_at_speed and s_hint >= s_end:
            status, message = SimStatus.STOPPED_SHORT, f"reached the end of the path at t = {t:.2f} s"
            break
        if abs(u) < REST_SPEED and abs(v) < REST_SPEED and abs(r) < REST_YAW_RATE and ctrl.finished:
            status, message = SimStatus.STOPPED_SHORT, f"at rest at t = {t:.2f} s"
            break
        if k == step_limit:
            break
        try:
            plant.advance((v_r, v_l))
        except PlantDiverged as exc:
            status, message = SimStatus.DIVERGED, f"the plant diverged at t = {t:.2f} s: {exc}"
            break

    n = k + 1
    goal = path.end
    final = math.hypot(state[State.X] - goal.x, state[State.Y] - goal.y)
    if status is SimStatus.STOPPED_SHORT and final <= cfg.goal_tolerance:
        how = f"at the end of the path at {u:.2f} m/s" if end_at_speed else "at rest"
        status, message = SimStatus.COMPLETED, f"{how} {final:.3f} m from the goal at t = {n * period - period:.2f} s"
    elif status is SimStatus.STOPPED_SHORT:
        message = f"{message}, {final:.3f} m from the goal (tolerance {cfg.goal_tolerance:g} m)"
    log_extra = np.array(extra_rows, dtype=float).reshape(n, len(EXTRA_COLUMNS))
    err = log_extra[:, EXTRA_COLUMNS.index("error")]
    columns = (*EXTRA_COLUMNS, *STATE_NAMES, *OUTPUT_NAMES, *tel_names)
    data = np.concatenate([log_extra, log_state[:n], log_out[:n], log_tel[:n]], axis=1)
    sim_log = SimLog(columns, data)
    wheel_rms = None
    if "ctrl_ref_r" in columns:
        dr = sim_log["omega_r"] - sim_log["ctrl_ref_r"]
        dl = sim_log["omega_l"] - sim_log["ctrl_ref_l"]
        wheel_rms = float(np.sqrt(np.mean(0.5 * (dr * dr + dl * dl))))
    mu_estimate = ctrl.mu_estimate
    mu_patches = patch_estimates(problem, sim_log) if mu_estimate is not None else ()
    return SimResult(
        problem=problem.name,
        controller=ctrl.name,
        seed=seed,
        status=status,
        message=message,
        time=float((n - 1) * period),
        error_max=float(np.max(err)),
        error_rms=float(np.sqrt(np.mean(err * err))),
        error_final=float(final),
        slip_time=float(slip_steps * period),
        slip_events=int(slip_events),
        control_period=period,
        substeps=plant.substeps,
        log=sim_log,
        mpc=ctrl.mpc_stats(),
        mu_estimate=mu_estimate,
        mu_patches=mu_patches,
        wheel_error_rms=wheel_rms,
        plan_time=float(traj.duration),
        wall_time=clock.perf_counter() - wall0,
    )
