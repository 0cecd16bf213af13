"""The NMPC: RTI against converged solves in closed loop, constraints, failure handling."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from planmpc.control.estimator import BodyEstimate
from planmpc.control.nmpc import NmpcSettings, Ocp, SolveMode
from planmpc.control.nmpc.solution import OcpSolution, SolveStatus
from planmpc.control.nmpc.tracker import NmpcTracker, WheelPlan
from planmpc.loader import load_problem
from planmpc.planning import plan_heuristic
from planmpc.quasistatic import GRAVITY, body_contact_forces

SETTINGS = NmpcSettings()


@pytest.fixture(scope="module")
def fig4():
    problem = load_problem("paper-fig4")
    return problem, plan_heuristic(problem).trajectory, Ocp(problem.robot, problem.limits, SETTINGS)


def unicycle(x: np.ndarray, a: float, alpha: float, h: float) -> np.ndarray:
    """One RK4 step of the world-frame unicycle with acceleration inputs: a plant independent of the OCP's path frame."""

    def f(s: np.ndarray) -> np.ndarray:
        return np.array([s[3] * math.cos(s[2]), s[3] * math.sin(s[2]), s[4], a, alpha])

    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def closed_loop(problem, traj, ocp, mode, mu=0.8, tracker_kwargs=None):
    """Run the tracker on an ideal unicycle (exact state, no slip)."""
    sub = 10
    tracker = NmpcTracker(problem, traj, SETTINGS, mode, ocp=ocp, **(tracker_kwargs or {}))
    x = np.array([problem.path.start.x, problem.path.start.y, problem.path.start.heading, 0.0, 0.0])
    props = problem.robot.mass_properties
    lateral, t = [], 0.0
    for _ in range(int(traj.duration / SETTINGS.dt) + 40):
        est = BodyEstimate(x[0], x[1], x[2], x[3], 0.0, x[4], 0.0, 0.0, 0.01, 0.01)
        tracker.update(t, est, lambda s: np.full(np.shape(s), mu), props)
        lateral.append(tracker.lateral)
        plan = tracker.plan
        for i in range(sub):
            tau = t + (i + 0.5) * SETTINGS.dt / sub
            k = min(int((tau - plan.t0) // plan.dt), len(plan.a) - 1)
            x = unicycle(x, plan.a[k], plan.alpha[k], SETTINGS.dt / sub)
        t += SETTINGS.dt
        if tracker.at_goal and abs(x[3]) < 0.02:
            break
    return np.array(lateral), x, tracker


def test_rti_tracks_like_the_converged_solver(fig4):
    problem, traj, ocp = fig4
    lat_rti, x_rti, tr_rti = closed_loop(problem, traj, ocp, SolveMode.RTI)
    lat_ipopt, x_ipopt, tr_ipopt = closed_loop(problem, traj, ocp, SolveMode.CONVERGED)
    rms_rti, rms_ipopt = np.sqrt(np.mean(lat_rti**2)), np.sqrt(np.mean(lat_ipopt**2))
    assert rms_rti == pytest.approx(rms_ipopt, rel=0.10)
    assert np.max(np.abs(lat_rti)) == pytest.approx(np.max(np.abs(lat_ipopt)), rel=0.20)
    # On its own model the path-parametric NMPC meets each line-arc junction with the yaw rate already
    # ramping (alpha_max), cutting it by a few centimetres (measured: 3.1 cm).
    assert np.max(np.abs(lat_rti)) < 0.04
    end = problem.path.end
    for x in (x_rti, x_ipopt):
        assert np.hypot(x[0] - end.x, x[1] - end.y) < 0.05
    assert tr_rti.stats.failures == 0 and tr_ipopt.stats.failures == 0


def test_solution_respects_friction_and_limits(fig4):
    problem, traj, ocp = fig4
    lim = problem.limits
    settings = dataclasses.replace(SETTINGS, ipopt_max_iter=500, belief_stage=0)  # the friction rows at the belief on every stage
    tracker = NmpcTracker(problem, traj, settings, SolveMode.CONVERGED, ocp=Ocp(problem.robot, lim, settings))
    props = problem.robot.mass_properties
    mu = 0.3
    # on the path at 1.5 m/s, 0.4 m before the arc of radius 0.75, on a slippery floor
    at = problem.path.at(3.6)
    est = BodyEstimate(float(at.x), float(at.y), float(at.heading), 1.5, 0.0, 0.0, 0.0, 0.0, 0.01, 0.01)
    tracker.s = 3.6  # the progress the projection window follows
    tracker.update(0.0, est, lambda s: np.full(np.shape(s), mu), props)
    sol = tracker.last
    assert sol.ok
    x, u = sol.x, sol.u
    assert np.all(np.abs(u[:, 0]) <= lim.a_max + 1e-6) and np.all(np.abs(u[:, 1]) <= lim.alpha_max + 1e-6)
    assert np.all(x[1:, 3] <= lim.v_max + 1e-6) and np.all(np.abs(x[1:, 4]) <= lim.omega_max + 1e-6)
    f = body_contact_forces(problem.robot, props.mass, props.cog, props.yaw_inertia, x[:-1, 3], x[:-1, 4], u[:, 0], u[:, 1])
    fy_r = u[:, 2] * props.mass * GRAVITY
    n0 = 0.5 * props.mass * GRAVITY * (problem.robot.wheelbase - props.cog[0]) / problem.robot.wheelbase
    for fx, fy, n in ((f.fx_r, fy_r, f.n_r), (f.fx_l, f.fy - fy_r, f.n_l)):
        cap = SETTINGS.mu_margin * mu * n
        # the friction rows: |F|^2 / (mu n0)^2 - (n / n0)^2 <= slack
        excess = (fx**2 + fy**2 - cap**2) / (SETTINGS.mu_margin * mu * n0) ** 2
        assert np.all(excess <= sol.slack + 1e-6)
    # The preference is the heuristic's 1.5 m/s through the arc: 1.5^2 / 0.75 = 3 m/s^2 is beyond mu 0.3, so it slows down.
    assert np.min(x[:, 3]) < 1.2


class FailingSolver:
    """A solver that always fails (to exercise the tracker's failure handling)."""

    last_z = None

    def solve(self, p, x0, guess=None, v_min=None):
        return OcpSolution(SolveStatus.FAILED, None, None, None, 0.1, 0, "forced failure")

    def reset(self):
        pass


def test_failures_keep_the_shifted_plan_then_fall_back(fig4):
    problem, traj, ocp = fig4
    calls = []

    def fallback(s, v):
        calls.append((s, v))
        return traj

    tracker = NmpcTracker(problem, traj, SETTINGS, SolveMode.RTI, fallback=fallback, ocp=ocp)
    props = problem.robot.mass_properties
    est = BodyEstimate(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.01, 0.01)
    mu = lambda s: np.full(np.shape(s), 0.8)  # noqa: E731
    tracker.update(0.0, est, mu, props)
    good = tracker.plan
    assert good is not None
    tracker.solver = FailingSolver()
    for k in range(1, SETTINGS.failures_before_fallback):
        tracker.update(k * SETTINGS.dt, est, mu, props)
        assert tracker.plan is good  # the previous solution, read at later times: shifted
    assert tracker.stats.failures == SETTINGS.failures_before_fallback - 1 and not calls
    tracker.update(SETTINGS.failures_before_fallback * SETTINGS.dt, est, mu, props)
    assert calls and tracker.stats.fallbacks == 1
    wr, wl = tracker.wheel_speeds(0.3)
    assert np.isfinite(wr) and np.isfinite(wl)


def test_without_fallback_the_tracker_stops(fig4):
    problem, traj, ocp = fig4
    tracker = NmpcTracker(problem, traj, SETTINGS, SolveMode.RTI, ocp=ocp)
    tracker.solver = FailingSolver()
    est = BodyEstimate(1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.01, 0.01)
    for k in range(SETTINGS.failures_before_fallback):
        tracker.update(k * SETTINGS.dt, est, lambda s: np.full(np.shape(s), 0.8), problem.robot.mass_properties)
    assert tracker.stats.stops >= 1
    v, _ = tracker.plan.at(10.0)
    assert v == 0.0
    assert tracker.wheel_speeds(10.0) == (0.0, 0.0)


def _friction_excess(problem, sol, mu):
    """Each stage's friction-row value of both wheels at ``mu`` (<= slack where the row holds), shape (2, K)."""
    props = problem.robot.mass_properties
    x, u = sol.x, sol.u
    f = body_contact_forces(problem.robot, props.mass, props.cog, props.yaw_inertia, x[:-1, 3], x[:-1, 4], u[:, 0], u[:, 1])
    fy_r = u[:, 2] * props.mass * GRAVITY
    n0 = 0.5 * props.mass * GRAVITY * (problem.robot.wheelbase - props.cog[0]) / problem.robot.wheelbase
    cap = SETTINGS.mu_margin * mu
    return np.array([(fx**2 + fy**2 - (cap * n) ** 2) / (cap * n0) ** 2 for fx, fy, n in ((f.fx_r, fy_r, f.n_r), (f.fx_l, f.fy - fy_r, f.n_l))])


def test_first_stages_ask_for_the_nominal_floor_and_the_rest_for_the_belief(fig4):
    # on the arc of radius 0.75 at 1.5 m/s on mu 0.3: the cornering alone asks more than the belief allows
    problem, traj, _ = fig4
    settings = dataclasses.replace(SETTINGS, ipopt_max_iter=500)
    tracker = NmpcTracker(problem, traj, settings, SolveMode.CONVERGED, ocp=Ocp(problem.robot, problem.limits, settings))
    arc_start = float(np.cumsum(problem.path.section_lengths)[0])
    s0 = arc_start + 0.3
    at = problem.path.at(s0)
    est = BodyEstimate(float(at.x), float(at.y), float(at.heading), 1.5, 0.0, 1.5 * float(at.curvature), 0.0, 0.0, 0.01, 0.01)
    tracker.s = s0
    tracker.update(0.0, est, lambda s: np.full(np.shape(s), 0.3), problem.robot.mass_properties)
    sol = tracker.last
    assert sol.ok
    k = settings.belief_stage
    at_belief = _friction_excess(problem, sol, 0.3) - sol.slack
    at_nominal = _friction_excess(problem, sol, 0.8) - sol.slack
    assert at_belief[:, :k].max() > 0.05  # the path-holding force of the nominal floor, now
    assert at_nominal[:, :k].max() <= 1e-6
    assert at_belief[:, k:].max() <= 1e-6  # the speed shed for what lies ahead: at the belief
    # once the belief has stood longer than belief_stage_hold, every stage plans at it
    tracker.belief_changed_at = -settings.belief_stage_hold - 0.01
    tracker.t_next = -math.inf
    tracker.update(0.0, est, lambda s: np.full(np.shape(s), 0.3), problem.robot.mass_properties)
    sol = tracker.last
    assert sol.ok
    assert (_friction_excess(problem, sol, 0.3) - sol.slack).max() <= 1e-6


def test_wheel_plan_is_piecewise_linear():
    plan = WheelPlan(1.0, 0.1, np.array([0.0, 0.1, 0.3]), np.zeros(3), np.array([1.0, 2.0]), np.zeros(2))
    assert plan.at(1.05) == pytest.approx((0.05, 0.0))
    assert plan.at(1.15) == pytest.approx((0.2, 0.0))
    assert plan.at(5.0) == pytest.approx((0.3, 0.0))
    assert plan.at(0.0) == pytest.approx((0.0, 0.0))


@pytest.mark.parametrize("ground", [1.2, -0.8, 0.05])
@pytest.mark.parametrize("slip", [0.0, 0.03, -0.03, 0.2, -0.2])
def test_rim_speed_gives_the_slip_the_plant_defines(ground, slip):
    from planmpc.tyre_law import rim_speed

    # the plant's steady slip: (omega R - u) / max(|omega R|, |u|), along the motion when driving
    slip_along = slip if ground > 0 else -slip
    rim = float(rim_speed(ground, slip_along))
    assert (rim - ground) / max(abs(rim), abs(ground)) == pytest.approx(slip_along, abs=1e-12)


def test_the_wheel_references_carry_the_planned_slip(fig4):
    problem, traj, ocp = fig4
    tracker = NmpcTracker(problem, traj, SETTINGS, SolveMode.RTI, ocp=ocp)
    k = 4
    v, w = np.full(k + 1, 1.0), np.zeros(k + 1)
    braking = np.full(k, -0.05)
    tracker.plan = WheelPlan(0.0, SETTINGS.dt, v, w, np.zeros(k), np.zeros(k), braking, braking)
    wr, wl = tracker.wheel_speeds(0.01)
    rolling = 1.0 / problem.robot.wheel_radius
    assert wr == pytest.approx(0.95 * rolling) and wl == pytest.approx(0.95 * rolling)  # braking: the rims lag
    tracker.plan = WheelPlan(0.0, SETTINGS.dt, v, w, np.zeros(k), np.zeros(k))
    assert tracker.wheel_speeds(0.01)[0] == pytest.approx(rolling)  # no slip planned: rolling


def test_the_offset_costs_quadratically_near_the_path_and_linearly_far_from_it():
    from planmpc.control.nmpc.ocp import offset_residual

    scale = SETTINGS.offset_scale
    assert scale > 0
    e = np.linspace(-2.0, 2.0, 4001)
    r = offset_residual(e, scale)
    assert np.all(np.diff(r) > 0) and np.allclose(r, -r[::-1])  # increasing and odd
    near = np.abs(e) <= 0.01 * scale
    assert np.allclose(r[near] ** 2, e[near] ** 2, rtol=1e-4, atol=0)
    far = np.array([50.0, 100.0]) * scale
    assert np.allclose(offset_residual(far, scale) ** 2 / far, scale, rtol=0.02)  # cost ~ scale |e|
    assert np.array_equal(offset_residual(e, 0.0), e)  # 0: quadratic everywhere


def test_the_stop_at_the_goal_is_issued_once_and_kept(fig4):
    # A heavy robot turning in place at the goal: the wheels shed the motion more slowly than the stop asks.
    # Re-issued from each new estimate, the stop would restart from the motion still there and never end.
    problem, traj, ocp = fig4
    tracker = NmpcTracker(problem, traj, SETTINGS, SolveMode.RTI, ocp=ocp)
    end = problem.path.end
    tracker.s = problem.path.length - 0.01
    est = BodyEstimate(float(end.x), float(end.y), float(end.heading), 0.02, 0.0, 0.3, 0.0, 0.0, 0.01, 0.01)
    mu = lambda s: np.full(np.shape(s), 0.8)  # noqa: E731
    tracker.update(0.0, est, mu, problem.robot.mass_properties)
    stop = tracker.plan
    assert tracker.stats.stops == 1 and stop is not None and stop.at(0.0)[1] == pytest.approx(0.3)
    for k in range(1, 4):
        tracker.update(k * SETTINGS.dt, est, mu, problem.robot.mass_properties)  # the robot still turns at 0.3 rad/s
    assert tracker.stats.stops == 1 and tracker.plan is stop
    assert tracker.wheel_speeds(3 * SETTINGS.dt) == pytest.approx((0.0, 0.0), abs=1e-9)  # at rest by then, as first asked


def test_a_robot_that_slid_past_the_goal_is_not_done_and_backs_up(fig4):
    # Ice on the last metres of the approach: the robot comes to rest 0.18 m past the goal, on the end's
    # tangent. Done there, the run would end 0.18 m from the goal; the NMPC must bring it back instead.
    problem, traj, ocp = fig4
    tracker = NmpcTracker(problem, traj, SETTINGS, SolveMode.RTI, ocp=ocp)
    end = problem.path.end
    c, sn = math.cos(float(end.heading)), math.sin(float(end.heading))
    mu = lambda s: np.full(np.shape(s), 0.8)  # noqa: E731
    tracker.s = problem.path.length - 0.01
    t = traj.duration + 1.0  # the plan has ended
    for past, done in ((0.18, False), (0.03, True)):
        est = BodyEstimate(float(end.x) + past * c, float(end.y) + past * sn, float(end.heading), 0.0, 0.0, 0.0, 0.0, 0.0, 0.01, 0.01)
        tracker.update(t, est, mu, problem.robot.mass_properties)
        t += SETTINGS.dt
        assert tracker.s == pytest.approx(problem.path.length + past, abs=1e-6)
        assert tracker.at_goal is done
    tracker = NmpcTracker(problem, traj, SETTINGS, SolveMode.RTI, ocp=ocp)
    tracker.s = problem.path.length - 0.01
    est = BodyEstimate(float(end.x) + 0.18 * c, float(end.y) + 0.18 * sn, float(end.heading), 0.0, 0.0, 0.0, 0.0, 0.0, 0.01, 0.01)
    tracker.update(traj.duration + 1.0, est, mu, problem.robot.mass_properties)
    sol = tracker.last
    assert sol is not None and sol.ok and sol.x is not None
    assert sol.x[-1, 0] < problem.path.length + 0.1 and np.min(sol.x[:, 3]) < -0.05  # reversing towards the goal


def test_a_robot_far_past_the_goal_backs_up_at_v_reverse_and_one_near_it_settles_at_v_min(fig4):
    # 0.5 m past the goal (ice on the last metre, mixed-2741): backing up at v_min (-0.1 m/s) takes 5 s, longer
    # than the time margin has left; the robot backs up at up to v_reverse instead. Inside the tolerance v_min.
    problem, traj, ocp = fig4
    end = problem.path.end
    c, sn = math.cos(float(end.heading)), math.sin(float(end.heading))
    mu = lambda s: np.full(np.shape(s), 0.8)  # noqa: E731
    assert SETTINGS.v_reverse > -SETTINGS.v_min
    for past, lowest in ((0.5, -SETTINGS.v_reverse), (0.07, SETTINGS.v_min)):
        tracker = NmpcTracker(problem, traj, SETTINGS, SolveMode.RTI, ocp=ocp)
        tracker.s = problem.path.length - 0.01
        est = BodyEstimate(float(end.x) + past * c, float(end.y) + past * sn, float(end.heading), 0.0, 0.0, 0.0, 0.0, 0.0, 0.01, 0.01)
        tracker.update(traj.duration + 1.0, est, mu, problem.robot.mass_properties)
        sol = tracker.last
        assert sol is not None and sol.ok and sol.x is not None
        assert np.min(sol.x[:, 3]) >= lowest - 1e-6
        if past > 0.1:
            assert np.min(sol.x[:, 3]) < 2.0 * SETTINGS.v_min  # faster than v_min allows
    length = problem.path.length
    assert tracker._v_min(length + 0.05) is None and tracker._v_min(length - 1.0) is None
    assert tracker._v_min(length + 0.5) == -SETTINGS.v_reverse
    lbz, _ = ocp.bounds(np.zeros(ocp.ix.shape[1]), -0.7)
    assert np.all(lbz[ocp.ix[1:, 3]] == -0.7) and lbz[ocp.ix[0, 3]] == 0.0  # every stage but the fixed first
    assert np.all(ocp.bounds(np.zeros(ocp.ix.shape[1]))[0][ocp.ix[1:, 3]] == SETTINGS.v_min)


def test_an_initial_state_outside_the_bounds_is_brought_back_at_the_limits_rates(fig4):
    # A slide spins the robot past omega_max (loads-2931: 2.5 rad/s against 2.0), or it is still backing up
    # faster than v_min when back at the goal (mixed-2866): asked to be inside the bounds at the first stage,
    # the QP was infeasible (HPIPM: minimum step length). Each stage's bound widens to what it can reach.
    problem, _, ocp = fig4
    lim, dt = problem.limits, SETTINGS.dt
    x0 = np.zeros(ocp.ix.shape[1])
    x0[3], x0[4] = -0.4, 2.5
    lbz, ubz = ocp.bounds(x0)
    k = np.arange(1, SETTINGS.horizon + 1)
    assert np.allclose(lbz[ocp.ix[1:, 3]], np.minimum(SETTINGS.v_min, -0.4 + lim.a_max * dt * k))
    assert np.allclose(ubz[ocp.ix[1:, 4]], np.maximum(lim.omega_max, 2.5 - lim.alpha_max * dt * k))
    assert ubz[ocp.ix[-1, 4]] == lim.omega_max or 2.5 - lim.alpha_max * dt * SETTINGS.horizon > lim.omega_max
    assert np.all(ubz[ocp.ix[1:, 3]] == lim.v_max) and np.all(lbz[ocp.ix[1:, 4]] == -lim.omega_max)  # the other sides kept
    x0[3], x0[4] = 1.0, 0.5  # inside: the bounds of the settings
    lbz, ubz = ocp.bounds(x0)
    assert np.array_equal(lbz[ocp.ix[1:]], ocp.lbz[ocp.ix[1:]]) and np.array_equal(ubz[ocp.ix[1:]], ocp.ubz[ocp.ix[1:]])


def test_at_the_goal_an_offset_to_the_side_is_held_and_one_along_the_path_driven_out(fig4):
    # At rest 7 cm beside the goal (inside the tolerance, 10 cm): moving along the path cannot mend a sideways
    # offset, and shuffling back and forth there ran mixed-2603 into its time limit. 7 cm short of it is driven.
    problem, traj, ocp = fig4
    end = problem.path.end
    c, sn = math.cos(float(end.heading)), math.sin(float(end.heading))
    mu = lambda s: np.full(np.shape(s), 0.8)  # noqa: E731
    for (along, side), held in (((0.0, 0.07), True), ((-0.07, 0.0), False)):
        tracker = NmpcTracker(problem, traj, SETTINGS, SolveMode.RTI, ocp=ocp)
        tracker.s = problem.path.length - 0.1
        x, y = float(end.x) + along * c - side * sn, float(end.y) + along * sn + side * c
        tracker.update(traj.duration + 1.0, BodyEstimate(x, y, float(end.heading), 0.0, 0.0, 0.0, 0.0, 0.0, 0.01, 0.01), mu, problem.robot.mass_properties)
        assert (tracker.stats.stops == 1) is held and (tracker.stats.solves == 0) is held
