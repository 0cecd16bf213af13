"""The low-level controller: complete when built, sane commands, references, finishing."""

from __future__ import annotations

import math

import numpy as np

from planmpc.control.low_level import LowLevelController, LowLevelDesign
from planmpc.control.registry import CONTROLLER_NAMES, build_controller
from planmpc.loader import load_problem
from planmpc.planning import plan_heuristic
from planmpc.sim.sensors import SensorReading

PROBLEM = load_problem("paper-fig4")
TRAJ = plan_heuristic(PROBLEM).trajectory


def reading(t: float, wr: float, wl: float) -> SensorReading:
    return SensorReading(t, 0, 0, wr, wl, 0.0, 0.0, 0.0, None)


def test_registry_builds_low_and_fixed():
    assert set(CONTROLLER_NAMES) >= {"low", "fixed"}
    low = build_controller("low", PROBLEM, TRAJ, 0.01, TRAJ.duration + 1)
    fixed = build_controller("fixed", PROBLEM, TRAJ, 0.01, TRAJ.duration + 1)
    assert low.name == "low" and fixed.name == "fixed"
    assert type(low.wheels[0]).__name__ == "AdaptiveWheelPid" and type(fixed.wheels[0]).__name__ == "WheelPid"


def test_commands_are_always_finite_and_within_the_supply():
    ctrl = LowLevelController(PROBLEM.robot, TRAJ, 0.01, TRAJ.duration + 1)
    vmax = PROBLEM.robot.motor.voltage_max
    rng = np.random.default_rng(0)
    for k in range(400):
        w = rng.choice([math.nan, math.inf, -math.inf, 1e9, rng.normal(10, 10)], size=2)
        v = ctrl.step(reading(k * 0.01, float(w[0]), float(w[1])))
        assert all(math.isfinite(x) and -vmax <= x <= vmax for x in v)
    assert ctrl.telemetry.shape == (len(ctrl.telemetry_names),)


def test_finishes_after_the_reference():
    ctrl = LowLevelController(PROBLEM.robot, TRAJ, 0.01, TRAJ.duration + 1, LowLevelDesign(adaptation=None))
    ctrl.step(reading(1.0, 0.0, 0.0))
    assert not ctrl.finished
    ctrl.step(reading(TRAJ.duration + 0.5, 0.0, 0.0))
    assert ctrl.finished
    assert ctrl.ref_r[0] >= 0.0 and abs(ctrl.ref_r[-1]) < 1e-9  # starts from rest, ends at rest


def test_model_schedule_follows_the_loads_on_board():
    """fixed with model_schedule: the wheel model is the loaded robot's from the planned arrival at a load event."""
    import pytest

    from planmpc.control.wheel_model import WheelModel

    problem = load_problem("payload")
    traj = plan_heuristic(problem).trajectory
    ctrl = build_controller("fixed", problem, traj, 0.01, traj.duration + 1, model_schedule=True)
    events = ctrl._schedule
    assert len(events) >= 2 and events[0][0] == 0
    empty = WheelModel.nominal(problem.robot, problem.mass_properties_at(0.0), 0.01)
    assert events[0][1] == pytest.approx(empty, rel=1e-12)
    k, loaded = events[1]
    s_k = float(traj.at_time(k * 0.01).s)
    assert loaded == pytest.approx(WheelModel.nominal(problem.robot, problem.mass_properties_at(s_k), 0.01), rel=1e-12)
    assert loaded.b1 < empty.b1  # heavier: less acceleration per volt
    for step in range(k + 1):
        ctrl.step(reading(step * 0.01, 0.0, 0.0))
    assert all(w.model == loaded for w in ctrl.wheels)
    plain = build_controller("fixed", problem, traj, 0.01, traj.duration + 1)
    for step in range(k + 1):
        plain.step(reading(step * 0.01, 0.0, 0.0))
    assert all(w.model == empty for w in plain.wheels)
    with pytest.raises(ValueError, match="fixed-gain"):
        LowLevelController(problem.robot, traj, 0.01, traj.duration + 1, LowLevelDesign(model_schedule=True))
