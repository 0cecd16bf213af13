"""The documented Python API: one place exports it, options are keyword-only, defaults match the CLI."""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest

import planmpc
from planmpc.cli import main


def test_all_is_the_documented_api_and_everything_in_it_has_a_numpydoc_docstring():
    assert set(planmpc.__all__) == {
        "Command", "InputError", "Limits", "PathSpec", "Problem", "Reading", "RobotController",
        "bundled_problems", "check", "compare", "load_problem", "plan", "problem_from_dict",
        "run_experiment", "simulate", "write_experiment",
    }
    for name in planmpc.__all__:
        obj = getattr(planmpc, name)
        assert obj.__doc__ and len(obj.__doc__.strip()) > 20, name


@pytest.mark.parametrize("name", ["plan", "compare", "simulate", "run_experiment", "problem_from_dict", "RobotController"])
def test_options_are_keyword_only(name):
    sig = inspect.signature(getattr(planmpc, name))
    params = [p for p in sig.parameters.values() if p.name != "self"]
    positional = [p.name for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    assert len(positional) <= 1, positional  # the problem (or data) only
    assert all(p.kind is p.KEYWORD_ONLY for p in params[len(positional):])


def test_simulate_defaults_to_combined_like_the_cli(capsys):
    assert inspect.signature(planmpc.simulate).parameters["controller"].default == "combined"
    problem = planmpc.load_problem("paper-fig4")
    run = planmpc.simulate(problem, controller="low", seed=2)
    assert main(["simulate", "paper-fig4", "--controller", "low", "--seed", "2", "--json", "-q"]) == 0
    import json

    assert json.loads(capsys.readouterr().out) == run.as_dict()


def test_plan_matches_the_cli_for_every_profile(capsys):
    import json

    problem = planmpc.load_problem("hairpin")
    for profile in ("heuristic", "ruckig", "optimal"):
        plan = planmpc.plan(problem, profile=profile)
        assert main(["plan", "hairpin", "--profile", profile, "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["total_time"] == pytest.approx(plan.total_time, rel=1e-12)
    with pytest.raises(ValueError, match="profile"):
        planmpc.plan(problem, profile="fastest")  # type: ignore[arg-type]


def test_problem_from_dict_validates_like_a_file():
    data = {"path": {"sections": [{"type": "line", "length": 4.0}, {"type": "arc", "radius": 1.0, "turn_deg": 90.0}]}}
    problem = planmpc.problem_from_dict(data, name="mine")
    assert problem.name == "mine" and problem.path.length == pytest.approx(4.0 + math.pi / 2)
    with pytest.raises(planmpc.InputError, match=r"mine: path.sections\[1\].radius: expected a number from 0.001"):
        planmpc.problem_from_dict({"path": {"sections": [data["path"]["sections"][0], {"type": "arc", "radius": 1e-4, "turn_deg": 9.0}]}}, name="mine")


def test_compare_and_check_agree():
    problem = planmpc.load_problem("paper-fig4")
    cmp = planmpc.compare(problem)
    for name, result in cmp.methods.items():
        again = planmpc.check(problem, result.plan.trajectory)
        assert again.friction_use_max == pytest.approx(result.check.friction_use_max, rel=1e-12), name


class NoSlipPlant:
    """The smallest own plant: wheels that follow their commanded references exactly (ideal wheel loops)."""

    def __init__(self, problem):
        self.r_w, self.track = problem.robot.wheel_radius, problem.robot.track
        p = problem.path.start
        self.x, self.y, self.h = p.x, p.y, p.heading
        self.w_r = self.w_l = 0.0

    def advance(self, w_r, w_l, dt):
        u, r = self.r_w * (w_r + w_l) / 2, self.r_w * (w_r - w_l) / self.track
        self.h += r * dt
        self.x += u * math.cos(self.h) * dt
        self.y += u * math.sin(self.h) * dt
        self.w_r, self.w_l = w_r, w_l


def test_robot_controller_in_an_own_loop_follows_the_path():
    problem = planmpc.load_problem("paper-fig4")
    ctrl = planmpc.RobotController(problem, controller="low")
    assert ctrl.period == problem.sim.control_period and ctrl.mu_estimate is None
    assert ctrl.horizon == pytest.approx(ctrl.trajectory.duration + problem.sim.time_margin)
    plant = NoSlipPlant(problem)
    worst = 0.0
    for k in range(int(ctrl.horizon / ctrl.period)):
        cmd = ctrl.step(planmpc.Reading(t=k * ctrl.period, omega_right=plant.w_r, omega_left=plant.w_l))
        assert isinstance(cmd, planmpc.Command)
        vmax = problem.robot.motor.voltage_max
        assert -vmax <= cmd.voltage_right <= vmax and -vmax <= cmd.voltage_left <= vmax
        plant.advance(cmd.wheel_speed_right, cmd.wheel_speed_left, ctrl.period)
        worst = max(worst, float(problem.path.project([[plant.x, plant.y]]).distance[0]))
        if ctrl.finished:
            break
    assert ctrl.finished
    # Ideal wheels that follow the references drive the path's shape; the references carry the slip
    # compensation of a real tyre and ramps across the yaw-rate steps, so without slip the robot turns
    # a little more than planned: decimetres, with no position feedback to correct them.
    assert worst < 0.5
    goal = problem.path.end
    assert math.hypot(plant.x - goal.x, plant.y - goal.y) < 0.5


@pytest.mark.parametrize("name", ["low", "combined"])
def test_robot_controller_is_the_simulators_controller(name):
    """The facade adds nothing: the same readings give the same voltages as the controller the simulator builds."""
    from planmpc.control.registry import build_controller, default_plan
    from planmpc.sim.sensors import SensorReading

    problem = planmpc.load_problem("paper-fig4")
    facade = planmpc.RobotController(problem, controller=name)
    traj = default_plan(name, problem).trajectory
    inner = build_controller(name, problem, traj, problem.sim.control_period, traj.duration + problem.sim.time_margin)
    rng = np.random.default_rng(0)
    for k in range(300):
        t = k * facade.period
        w_r, w_l, gyro, ax, ay = rng.normal(size=5) + np.array([min(t, 1.5) * 10, min(t, 1.5) * 10, 0, 0, 0])
        pose = (0.5 * min(t, 1.5) * t, 0.0, 0.0) if k % 5 == 0 else None
        cmd = facade.step(planmpc.Reading(t=t, omega_right=w_r, omega_left=w_l, gyro=gyro, accel_x=ax, accel_y=ay, pose=pose))
        raw = SensorReading(t, 0, 0, w_r, w_l, gyro, ax, ay, pose)
        assert (cmd.voltage_right, cmd.voltage_left) == inner.step(raw), k
        assert (cmd.wheel_speed_right, cmd.wheel_speed_left) == (inner.telemetry[0], inner.telemetry[1])


def test_robot_controller_rejects_what_it_cannot_run():
    problem = planmpc.load_problem("paper-fig4")
    with pytest.raises(ValueError, match="controller"):
        planmpc.RobotController(problem, controller="telepathy")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="period"):
        planmpc.RobotController(problem, controller="low", period=0.0)
    with pytest.raises(TypeError):
        planmpc.Reading(0.0, 1.0, 1.0)  # type: ignore[misc]  # keyword-only: units are in the names' docs


def test_combined_reports_its_friction_estimate():
    problem = planmpc.load_problem("paper-fig4")
    ctrl = planmpc.RobotController(problem, controller="combined")
    cmd = ctrl.step(planmpc.Reading(t=0.0, omega_right=0.0, omega_left=0.0, pose=(0.0, 0.0, 0.0)))
    assert ctrl.mu_estimate == pytest.approx(problem.surface.mu)
    assert np.isfinite([cmd.voltage_right, cmd.voltage_left, cmd.wheel_speed_right, cmd.wheel_speed_left]).all()


def test_the_controller_type_names_every_controller_the_registry_builds():
    from typing import get_args

    from planmpc.api import ControllerName
    from planmpc.control.registry import CONTROLLER_NAMES

    assert get_args(ControllerName) == CONTROLLER_NAMES


def test_simulate_caution_none_is_combined_fast_and_bad_caution_is_refused(capsys):
    import json

    problem = planmpc.load_problem("paper-fig4")
    bold = planmpc.simulate(problem, caution=None)
    fast = planmpc.simulate(problem, controller="combined-fast")
    assert bold.error_max == fast.error_max and bold.time == fast.time
    assert main(["simulate", "paper-fig4", "--caution", "none", "--json", "-q"]) == 0  # the same from the CLI
    cli = json.loads(capsys.readouterr().out)
    assert cli["error"] == bold.as_dict()["error"] and cli["time"] == bold.time
    for bad in (0.0, 1.5, "half"):
        with pytest.raises(ValueError, match="caution"):
            planmpc.simulate(problem, caution=bad)  # type: ignore[arg-type]
