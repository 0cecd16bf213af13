"""Closed-loop runs: the plant's physics and the low level, as the issue's "Must show" list states them.

Documented bounds (README, "The plant and the low level"):

- gentle demands on a dry floor: the pose integrated from the wheel speeds
  with the kinematic model (NOTES eqs. 5-12) stays within 0.5 % of the
  distance travelled of the plant's, the heading within 0.01 rad; 0.1 s means
  of u and r within 0.01 m/s and 0.01 rad/s of eqs. 5-6; the CoG's lateral
  velocity within 0.005 m/s of eq. 7's r L_R;
- adaptation: after the 40 kg load of ``heavy-load`` the 0.5 s moving rms of
  the wheel-speed error is below 0.15 rad/s from 3 s after the load to the
  end (the fixed-gain PID: above 0.2 rad/s).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from planmpc.control import registry
from planmpc.control.low_level import LowLevelController, LowLevelDesign
from planmpc.loader import load_problem
from planmpc.quasistatic import GRAVITY
from planmpc.sim.result import SimStatus
from planmpc.sim.simulator import simulate

from .problems import problem_from_toml, straight


def moving_rms(x: np.ndarray, n: int = 50) -> np.ndarray:
    """Root of the trailing n-sample mean of x^2."""
    return np.sqrt(np.convolve(x * x, np.ones(n) / n, mode="full")[: len(x)])


def test_gentle_demands_match_the_kinematic_model():
    problem = problem_from_toml(
        """
[limits]
v_max = 0.5
a_max = 0.3
[path]
[[path.sections]]
type = "line"
length = 2.0
[[path.sections]]
type = "arc"
radius = 2.0
turn_deg = 60.0
[[path.sections]]
type = "arc"
radius = 2.0
turn_deg = -60.0
[[path.sections]]
type = "line"
length = 1.0
""",
        "gentle",
    )
    r = simulate(problem, "low")
    assert r.completed and r.slip_time == 0.0
    log, robot = r.log, problem.robot
    rw, tr, lr = robot.wheel_radius, robot.track, robot.lr
    u_k = (log["omega_r"] + log["omega_l"]) * rw / 2  # eq. 5
    r_k = (log["omega_r"] - log["omega_l"]) * rw / tr  # eq. 6, CCW
    dt = r.control_period
    heading = log["heading"][0] + np.concatenate([[0.0], np.cumsum(0.5 * (r_k[1:] + r_k[:-1]) * dt)])  # eq. 8
    vx, vy = u_k * np.cos(heading), u_k * np.sin(heading)  # eqs. 9-10 (corrected) at the axle, v = 0
    x = log["x"][0] + np.concatenate([[0.0], np.cumsum(0.5 * (vx[1:] + vx[:-1]) * dt)])  # eqs. 11-12
    y = log["y"][0] + np.concatenate([[0.0], np.cumsum(0.5 * (vy[1:] + vy[:-1]) * dt)])
    travelled = np.sum(np.hypot(np.diff(log["x"]), np.diff(log["y"])))
    assert np.max(np.hypot(x - log["x"], y - log["y"])) < 0.005 * travelled
    assert np.max(np.abs(heading - log["heading"])) < 0.01
    mean = lambda a: np.convolve(a, np.ones(10) / 10, mode="valid")  # noqa: E731
    moving = mean(log["u"]) > 0.1
    assert np.max(np.abs(mean(log["u"] - u_k)[moving])) < 0.01
    assert np.max(np.abs(mean(log["r"] - r_k)[moving])) < 0.01
    v_cog = log["v"] + log["r"] * lr  # lateral velocity of the CoG
    assert np.max(np.abs(mean(v_cog - r_k * lr)[moving])) < 0.005  # eq. 7


def test_on_ice_friction_caps_the_acceleration_and_the_wheels_spin():
    problem = straight(6.0, mu=0.1)  # the heuristic profile demands 1.5 m/s^2
    r = simulate(problem, "low")
    robot, mu = problem.robot, 0.1
    # traction limit of the driven axle with longitudinal load transfer (independent of the plant's code):
    # m a = mu N_axle,  N_axle = m g - m (g x_g - a h) / wb
    a_limit = mu * GRAVITY * (1 - robot.lr / robot.wheelbase) / (1 - mu * robot.cg_height / robot.wheelbase)
    ax = r.log["ax"]
    assert np.max(ax) <= a_limit * (1 + 1e-6)
    assert np.max(ax) > 0.95 * a_limit  # and the plant does use all of it
    assert np.max(r.log["slip_r"]) > 0.3 and np.max(r.log["slip_l"]) > 0.3  # well above 0.1: spinning
    assert r.slip_time > 1.0 and r.slip_events >= 1
    assert r.as_dict()["slip"] == {"time": r.slip_time, "events": r.slip_events}


@pytest.mark.parametrize("turn", [90.0, -90.0])
def test_a_turn_beyond_the_friction_limit_slides_outward(turn):
    problem = problem_from_toml(
        f"""
[path]
[[path.sections]]
type = "line"
length = 4.0
[[path.sections]]
type = "arc"
radius = 1.0
turn_deg = {turn}
[[path.sections]]
type = "line"
length = 3.0
[surface]
mu = 0.8
[[surface.patches]]
s = [4.0, 5.5708]
mu = 0.1
""",
        "slide",
    )
    r = simulate(problem, "low")  # 2 m/s on a 1 m arc wants 4 m/s^2; the ice gives about 1
    lateral = r.log["lateral"]
    outward = -np.sign(turn) * lateral  # positive = outside of the turn
    assert np.max(outward) > 0.3 and np.max(-outward) < 0.05
    assert not r.completed and r.slip_time > 0.3


def test_dry_straight_line_within_5_cm():
    r = simulate(straight(10.0), "low")
    assert r.completed and r.error_max < 0.05 and r.error_final < 0.05


def test_dry_paper_fig4_within_10_cm_and_the_cost_of_the_junction_steps():
    problem = load_problem("paper-fig4")
    r = simulate(problem, "low")
    assert r.completed and r.error_max < 0.10 and r.slip_time == 0.0

    def no_preview(p, traj, period, horizon):
        return LowLevelController(p.robot, traj, period, horizon, LowLevelDesign(preview=0.0), mu=p.surface.mu, name="low-sharp")

    registry.CONTROLLERS["low-sharp"] = (no_preview, "test: the yaw-rate steps passed to the wheels unshaped")
    try:
        sharp = simulate(problem, "low-sharp")
    finally:
        del registry.CONTROLLERS["low-sharp"]
    assert sharp.error_max > 2 * r.error_max and sharp.slip_time > 0.1  # the steps saturate the inner wheel


def test_the_adaptive_pid_reconverges_after_a_40_kg_load_and_the_fixed_one_does_worse():
    problem = load_problem("heavy-load")
    assert problem.loads[0].mass == 40.0
    runs = {name: simulate(problem, name) for name in ("low", "fixed")}
    out = {}
    for name, r in runs.items():
        log = r.log
        t = log["t"]
        t_load = t[np.argmax(log["mass"] > problem.robot.mass + 1)]
        err = np.sqrt(0.5 * ((log["ctrl_ref_r"] - log["meas_omega_r"]) ** 2 + (log["ctrl_ref_l"] - log["meas_omega_l"]) ** 2))
        after = t > t_load
        out[name] = (np.sqrt(np.mean(err[after] ** 2)), np.max(moving_rms(err)[t > t_load + 3.0]), r)
    rms_low, settled_low, low = out["low"]
    rms_fixed, settled_fixed, _ = out["fixed"]
    assert low.completed and low.error_max < 0.10
    assert settled_low < 0.15 < 0.2 < settled_fixed
    assert rms_fixed > 1.3 * rms_low
    # the estimate moved from the empty robot's pole towards the loaded robot's (slower: closer to -1)
    from planmpc.control.wheel_model import WheelModel

    empty = WheelModel.nominal(problem.robot, problem.robot.mass_properties, 0.01)
    gain = low.log["ctrl_gain_r"][-1]
    a1_end = low.log["ctrl_b1_r"][-1] / gain - 1.0
    assert a1_end < empty.a1 - 0.01


def test_a_load_that_arrives_at_rest_knocks_the_robot_back():
    base = straight(12.0, extra="[[loads]]\nmass = 40.0\nposition = [0.1, 0.0, 0.3]\nat_s = 6.0\n[sim]\nload_pickup = \"at_rest\"\n")
    r = simulate(base, "low")
    log = r.log
    k = int(np.argmax(log["mass"] > 41))
    assert log["u"][k] == pytest.approx(0.5 * log["u"][k - 1], rel=0.02)  # momentum: twice the mass, half the speed
    assert r.completed  # the wheel-angle loop catches up; no position feedback needed on a straight
    moving = simulate(dataclasses.replace(base, sim=dataclasses.replace(base.sim, load_pickup="moving")), "low")
    km = int(np.argmax(moving.log["mass"] > 41))
    assert moving.log["u"][km] == pytest.approx(moving.log["u"][km - 1], rel=1e-3)


def test_same_seed_same_json_and_no_exception_when_lost():
    problem = load_problem("oily-bend")  # the oily arc throws the low level off the path
    a, b = simulate(problem, "low", seed=7), simulate(problem, "low", seed=7)
    assert json.dumps(a.as_dict()) == json.dumps(b.as_dict())
    assert np.array_equal(a.log.data, b.log.data)
    assert a.status is SimStatus.LOST and not a.completed and a.as_dict()["completed"] is False
    assert a.as_dict()["mpc"] == {"solves": 0, "median_ms": 0.0, "p95_ms": 0.0, "max_ms": 0.0, "failures": 0, "fallbacks": 0}
    assert a.as_dict()["mu_estimate"] is None


def test_a_path_that_starts_and_ends_at_speed():
    problem = problem_from_toml(
        """
[path]
v_start = 1.0
v_end = 0.8
[[path.sections]]
type = "line"
length = 4.0
[[path.sections]]
type = "arc"
radius = 1.5
turn_deg = 90
[[path.sections]]
type = "line"
length = 3.0
""",
        "moving",
    )
    result = simulate(problem, "low")
    log = result.log
    assert log["u"][0] == pytest.approx(1.0) and log["omega_r"][0] == pytest.approx(1.0 / problem.robot.wheel_radius)
    assert np.all(log["u"][:20] > 0.9), "it starts rolling, not from rest"
    assert result.completed, result.message
    assert "at the end of the path" in result.message
    assert log["u"][-1] == pytest.approx(0.8, abs=0.1)
    assert log["s"][-1] >= problem.path.length - 2e-3
    assert result.error_final < 0.1
