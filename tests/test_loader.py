"""Problem files: every bundled problem loads; every kind of bad input is exit 2 with a one-line message."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

from planmpc.cli import main
from planmpc.errors import InputError
from planmpc.loader import bundled_problems, load_problem, resolve_problem

BASE = """
name = "t"
[robot]
mass = 40.0
[robot.motor]
resistance = 0.3
[limits]
v_max = 2.0
[path]
start = [0.0, 0.0]
heading_deg = 0.0
[[path.sections]]
type = "line"
length = 5.0
[[path.sections]]
type = "arc"
radius = 1.0
turn_deg = 90.0
[[path.sections]]
type = "line"
length = 2.0
[surface]
mu = 0.8
[[surface.patches]]
s = [1.0, 3.0]
mu = 0.2
[[loads]]
mass = 10.0
position = [0.1, 0.0, 0.3]
at_s = 1.0
until_s = 6.0
"""

WAYPOINTS = """
[path]
waypoints = [[0, 0], [6, 0], [6, 6]]
corner_radius = 1.0
"""


def run_check(tmp_path, text, capsys, name="problem.toml"):
    f = tmp_path / name
    f.write_text(text)
    code = main(["check", str(f)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_base_problem_is_valid(tmp_path, capsys):
    code, out, err = run_check(tmp_path, BASE, capsys)
    assert code == 0, err
    problem = load_problem(tmp_path / "problem.toml")
    assert problem.path.length == pytest.approx(7 + math.pi / 2)
    assert problem.loads[0].until_s == 6.0


@pytest.mark.parametrize("name", sorted(bundled_problems()))
def test_bundled_problems_check(name, capsys):
    assert main(["check", name]) == 0
    problem = load_problem(name)
    assert problem.description
    assert problem.path.length > 0


def test_waypoint_path_length_and_end(tmp_path):
    f = tmp_path / "w.toml"
    f.write_text(WAYPOINTS)
    p = load_problem(f)
    assert p.path.length == pytest.approx(10 + math.pi / 2, abs=1e-9)
    assert (p.path.end.x, p.path.end.y) == pytest.approx((6.0, 6.0), abs=1e-9)
    assert math.degrees(p.path.end.heading) == pytest.approx(90.0)


def test_waypoint_caps_follow_legs_and_corners():
    p = load_problem("warehouse")
    assert p.section_v_max == (2.0, 0.8, 1.2, 0.8, 1.6, 0.8, 0.8)


def replace(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


BAD = [
    # (mutation of BASE, key that must be named, words the message must hold)
    (("v_max = 2.0", "v_max = -1.0"), "limits.v_max", "positive"),
    (("radius = 1.0", "radius = 0.0"), "path.sections[1].radius", "positive"),
    (("mass = 40.0", "mass = nan"), "robot.mass", "finite"),
    (("mu = 0.8", "mu = inf"), "surface.mu", "finite"),
    (("mass = 40.0", "mass = -inf"), "robot.mass", "finite"),
    (("v_max = 2.0", "vmax = 2.0"), "limits.vmax", "did you mean 'v_max'"),
    (("radius = 1.0", "radus = 1.0"), "path.sections[1].radus", "did you mean 'radius'"),
    (("[limits]", "[limts]"), "limts", "did you mean 'limits'"),
    (("resistance = 0.3", "resistence = 0.3"), "robot.motor.resistence", "did you mean 'resistance'"),
    (("length = 5.0", 'length = "5"'), "path.sections[0].length", "expected a number, got string"),
    (("turn_deg = 90.0", "turn_deg = true"), "path.sections[1].turn_deg", "expected a number, got boolean"),
    (("start = [0.0, 0.0]", "start = [0.0]"), "path.start", "expected an array of 2 numbers"),
    (("start = [0.0, 0.0]", 'start = [0.0, "a"]'), "path.start", "item 1"),
    (('type = "arc"', 'type = "circle"'), "path.sections[1].type", "expected one of"),
    (("turn_deg = 90.0", "turn_deg = 0.0"), "path.sections[1].turn_deg", "non-zero"),
    (("turn_deg = 90.0", "turn_deg = 360.0"), "path.sections[1].turn_deg", "< 360"),
    (("turn_deg = 90.0", "turn_deg = -360.0"), "path.sections[1].turn_deg", "> -360"),
    (("length = 5.0", "to = [5.0, 1.0]"), "path.sections[0].to", "current heading"),
    (("length = 5.0", "length = 5.0\nto = [5.0, 0.0]"), "path.sections[0].length", "exactly one"),
    (("radius = 1.0\n", ""), "path.sections[1].radius", "missing"),
    (("s = [1.0, 3.0]", "s = [1.0, 300.0]"), "surface.patches[0].s", "path length"),
    (("s = [1.0, 3.0]", "s = [3.0, 1.0]"), "surface.patches[0].s", "s[0] < s[1]"),
    (("s = [1.0, 3.0]", "s = [-1.0, 3.0]"), "surface.patches[0].s", "0 <= s[0]"),
    (("at_s = 1.0", "at_s = 100.0"), "loads[0].at_s", "path length"),
    (("until_s = 6.0", "until_s = 0.5"), "loads[0].until_s", "at_s"),
    (("until_s = 6.0", "until_s = 60.0"), "loads[0].until_s", "path length"),
    (("position = [0.1, 0.0, 0.3]", "position = [0.1, 0.0]"), "loads[0].position", "3 numbers"),
    (("mass = 10.0", "mass = 0"), "loads[0].mass", "positive"),
    (("resistance = 0.3", "resistance = -0.3"), "robot.motor.resistance", "positive"),
    (("[robot]\nmass = 40.0", '[robot]\npreset = "fast"'), "robot.preset", "expected one of"),
    (("[robot]\nmass = 40.0", '[robot]\nmass = 40.0\nbody = "bodies/paper-cart.toml"'), "robot.mass", "conflicts"),
    (("[robot]\nmass = 40.0", '[robot]\nbody = "nowhere.toml"'), "robot.body", "no such file"),
    (('name = "t"', "name = 3"), "name", "expected a string"),
    (("[[path.sections]]\ntype = \"line\"\nlength = 5.0", "[[path.sections]]\nlength = 5.0"), "path.sections[0].type", "missing"),
]


@pytest.mark.parametrize("mutation, key, words", BAD, ids=[b[1] + ":" + b[2] for b in BAD])
def test_bad_input_is_one_line_naming_the_key(tmp_path, capsys, mutation, key, words):
    code, out, err = run_check(tmp_path, replace(BASE, *mutation), capsys)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "problem.toml" in lines[0]
    assert f"{key}:" in lines[0], lines[0]
    assert words in lines[0], lines[0]
    assert "Traceback" not in err


@pytest.mark.parametrize(
    "text, key, words",
    [
        (WAYPOINTS.replace("corner_radius = 1.0", "corner_radius = 7.0"), "path.corner_radius", "need"),
        (WAYPOINTS.replace("corner_radius = 1.0", "corner_radius = [1.0, 2.0]"), "path.corner_radius", "array of 1"),
        (WAYPOINTS.replace("corner_radius = 1.0", ""), "path.corner_radius", "missing"),
        (WAYPOINTS.replace("[6, 6]]", "[0, 0]]"), "path.waypoints", "reverses"),
        (WAYPOINTS + "heading_deg = 10.0\n", "path.heading_deg", "not allowed"),
        (WAYPOINTS + "[[path.sections]]\ntype='line'\nlength=1.0\n", "path.waypoints", "not both"),
        (WAYPOINTS.replace("waypoints = [[0, 0], [6, 0], [6, 6]]", "waypoints = [[0, 0]]"), "path.waypoints", "at least 2"),
        (WAYPOINTS + "leg_v_max = [1.0, -2.0]\n", "path.leg_v_max", "positive"),
        ("[path]\nv_start = 1.0\n", "path", "got neither"),
        ("name = 'x'\n", "path", "missing"),
        ("[path\nstart = 1", None, "TOML syntax error"),
    ],
)
def test_bad_paths_and_syntax(tmp_path, capsys, text, key, words):
    code, out, err = run_check(tmp_path, text, capsys)
    assert code == 2
    line = err.strip()
    assert "\n" not in line and "problem.toml" in line
    if key:
        assert f"{key}:" in line, line
    assert words in line, line


def test_missing_file_and_unknown_name(capsys):
    assert main(["check", "does/not/exist.toml"]) == 2
    assert "does/not/exist.toml: no such file" in capsys.readouterr().err
    assert main(["check", "paper-cours"]) == 2
    assert "did you mean 'paper-course'" in capsys.readouterr().err


def test_load_problem_raises_input_error(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text(replace(BASE, "mu = 0.8", "mu = -0.8"))
    with pytest.raises(InputError) as info:
        load_problem(f)
    assert info.value.key == "surface.mu"


def test_real_process_exit_code_and_no_traceback(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(replace(BASE, "radius = 1.0", "radius = -2"))
    proc = subprocess.run([sys.executable, "-m", "planmpc", "check", str(f)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "path.sections[1].radius: expected a positive number, got -2" in proc.stderr


def _with(extra: str):
    import tomllib
    from pathlib import Path

    from planmpc.loader import parse_problem

    text = '[path]\n[[path.sections]]\ntype = "line"\nlength = 2.0\n' + extra
    return parse_problem(tomllib.loads(text), Path("x.toml"))


def test_sim_sensor_and_tyre_tables():
    p = _with(
        "[sim]\ncontrol_period = 0.005\nmax_step = 0.0005\ngoal_tolerance = 0.2\nload_pickup = \"at_rest\"\n"
        "[sensors]\nencoder_counts = 4096\npose_rate = 10.0\npose_noise = 0.02\n"
        "[robot.tyre]\nslip_stiffness = 20.0\nrelaxation_length = 0.05\n"
    )
    assert (p.sim.control_period, p.sim.max_step, p.sim.goal_tolerance, p.sim.load_pickup) == (0.005, 0.0005, 0.2, "at_rest")
    assert (p.sensors.encoder_counts, p.sensors.pose_rate, p.sensors.pose_noise) == (4096, 10.0, 0.02)
    assert (p.robot.tyre.slip_stiffness, p.robot.tyre.relaxation_length, p.robot.tyre.speed_floor) == (20.0, 0.05, 0.05)
    d = _with("")
    assert d.sim.control_period == 0.01 and d.sensors.encoder_counts == 20480 and d.robot.tyre.slip_stiffness == 15.0


@pytest.mark.parametrize(
    "extra, key",
    [
        ("[sim]\ncontrol_period = -1\n", "sim.control_period"),
        ("[sim]\nmax_step = 0.5\n", "sim.max_step"),
        ("[sim]\nload_pickup = \"thrown\"\n", "sim.load_pickup"),
        ("[sim]\nstep = 0.001\n", "sim.step"),
        ("[sensors]\nencoder_counts = 10.5\n", "sensors.encoder_counts"),
        ("[sensors]\npose_noise = -0.1\n", "sensors.pose_noise"),
        ("[robot.tyre]\nslip_stiffness = 0\n", "robot.tyre.slip_stiffness"),
        ("[robot.motor]\ninductance = 0\n", "robot.motor.inductance"),
    ],
)
def test_bad_sim_sensor_tyre_values(extra, key):
    with pytest.raises(InputError) as info:
        _with(extra)
    assert info.value.key == key


def test_a_bundled_name_wins_over_a_directory_of_that_name(tmp_path, monkeypatch):
    # `planmpc experiment paper-course --out paper-course` leaves such a folder behind
    monkeypatch.chdir(tmp_path)
    (tmp_path / "paper-course").mkdir()
    assert resolve_problem("paper-course") == bundled_problems()["paper-course"]
    (tmp_path / "not-bundled").mkdir()
    with pytest.raises(InputError, match="expected a problem file, got a directory"):
        resolve_problem("not-bundled")
