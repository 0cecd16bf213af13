"""The exit-status contract on the inputs that used to break it: exit 2 (or 3) with one line, before long work.

Each case of the issue "A user's first hour" (item 1) is here: tiny and huge
numbers, deep nesting, special and huge files, many pieces, bad options,
numpy's warnings, a heavy load that leaves no admissible acceleration.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import pytest

from planmpc.cli import main

#: The commands every problem-file case runs through.
PROBLEM_COMMANDS = (
    ["check"],
    ["plan"],
    ["plan", "--profile", "ruckig"],
    ["plan", "--profile", "optimal"],
    ["compare"],
)

LINE = '[[path.sections]]\ntype = "line"\nlength = 3.0\n'


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def write(tmp_path: Path, text: str, name: str = "case.toml") -> Path:
    f = tmp_path / name
    f.write_text(text)
    return f


def assert_one_line(err: str, *words: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize(
    "text, key",
    [
        ('[path]\n[[path.sections]]\ntype = "arc"\nradius = 1.0\nturn_deg = 1e-300\n', "path.sections[0].turn_deg"),
        ('[path]\n[[path.sections]]\ntype = "line"\nlength = 1e-12\n', "path.sections[0].length"),
        ('[path]\n[[path.sections]]\ntype = "arc"\nradius = 1e-300\nturn_deg = 90.0\n', "path.sections[0].radius"),
        ('[path]\n[[path.sections]]\ntype = "arc"\nradius = 1e300\nturn_deg = 90.0\n', "path.sections[0].radius"),
        ("[path]\nv_start = 1e300\n" + LINE, "path.v_start"),
        ("[path]\nv_end = 1e300\n" + LINE, "path.v_end"),
        ("[limits]\nv_max = 1e-300\n[path]\n" + LINE, "limits.v_max"),
        ("[limits]\na_max = 1e-300\n[path]\n" + LINE, "limits.a_max"),
        ("[surface]\nmu = 1e-300\n[path]\n" + LINE, "surface.mu"),
        ('[path]\nwaypoints = [[0, 0], [1, 0], [1, 1]]\ncorner_radius = 1e-300\n', "path.corner_radius"),
        ("[path]\n" + LINE + "[surface]\n[[surface.patches]]\ns = [1.0, 1.0000001]\nmu = 0.2\n", "surface.patches[0].s"),
    ],
)
def test_tiny_and_huge_values_are_bad_input_for_every_command(tmp_path, capsys, text, key):
    f = write(tmp_path, text)
    for command in PROBLEM_COMMANDS:
        code, out, err = run(capsys, command[0], str(f), *command[1:])
        assert code == 2 and out == "", (command, err)
        assert_one_line(err, "case.toml", key, "expected")


def test_waypoint_fillet_leaving_a_sliver_is_bad_input(tmp_path, capsys):
    # tangent length 1 * tan(45 deg) = 1 on a leg of 1.0005 m leaves 0.5 mm of line (1e-6 m or less is dropped)
    f = write(tmp_path, "[path]\nwaypoints = [[0, 0], [1.0005, 0], [1.0005, 5]]\ncorner_radius = 1.0\n")
    code, _, err = run(capsys, "plan", str(f))
    assert code == 2
    assert_one_line(err, "case.toml", "path.corner_radius", "at least 0.001 m")


def test_deep_nesting_is_bad_input(tmp_path, capsys):
    f = write(tmp_path, "x = " + "[" * 1000 + "1" + "]" * 1000 + "\n[path]\n" + LINE)
    code, _, err = run(capsys, "check", str(f))
    assert code == 2
    assert_one_line(err, "case.toml", "nest")


@pytest.mark.parametrize("target", ["/dev/zero", "/dev/null", "/", "{huge}", "{fifo}"])
def test_a_body_that_is_no_regular_small_file_is_bad_input(tmp_path, capsys, target):
    huge = tmp_path / "huge.toml"
    with huge.open("wb") as fh:
        fh.truncate(64 * 2**20)  # sparse: 64 MiB of zeros
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    body = target.format(huge=huge, fifo=fifo)
    f = write(tmp_path, f'[robot]\nbody = "{body}"\n[path]\n' + LINE)
    for command in (["check"], ["body"], ["plan"]):
        code, _, err = run(capsys, command[0], str(f))
        assert code == 2, err
        assert_one_line(err, "case.toml", "robot.body")


@pytest.mark.parametrize("target", ["/dev/zero", "{huge}", "{dir}"])
def test_a_problem_that_is_no_regular_small_file_is_bad_input(tmp_path, capsys, target):
    huge = tmp_path / "huge.toml"
    with huge.open("wb") as fh:
        fh.truncate(64 * 2**20)
    (tmp_path / "dir.toml").mkdir()
    name = target.format(huge=huge, dir=tmp_path / "dir.toml")
    code, _, err = run(capsys, "check", name)
    assert code == 2
    assert_one_line(err, name, "expected")


def many_pieces(tmp_path: Path, n: int) -> Path:
    """A zig-zag of n arcs alternating left and right: n pieces."""
    sections = "".join(f'[[path.sections]]\ntype = "arc"\nradius = 1.0\nturn_deg = {30.0 if i % 2 else -30.0}\n' for i in range(n))
    return write(tmp_path, "[path]\n" + sections, "zigzag.toml")


def test_many_pieces_get_a_grid_that_fits(tmp_path, capsys):
    import json

    f = many_pieces(tmp_path, 1200)
    code, out, err = run(capsys, "plan", str(f), "--profile", "optimal", "--json")
    assert code == 0, err
    info = json.loads(out)["info"]
    assert info["pieces"] == 1200 and info["grid"] == 4800
    code, out, err = run(capsys, "compare", str(f), "--json")
    assert code == 0, err
    assert json.loads(out)["methods"]["optimal"]["info"]["grid"] == 4800


def test_a_grid_given_too_small_names_the_file_and_what_to_do(tmp_path, capsys):
    f = many_pieces(tmp_path, 300)
    for command in (["plan", "--profile", "optimal"], ["compare"]):
        code, _, err = run(capsys, command[0], str(f), *command[1:], "--grid", "200")
        assert code == 2
        assert_one_line(err, "zigzag.toml", "--grid", "at least 300", "leave it out")


def test_numpy_warnings_never_reach_stderr_unless_debug(tmp_path, capsys, monkeypatch):
    import numpy as np

    import planmpc.loader as loader

    real = loader.load_problem

    def noisy(name):
        np.divide(np.zeros(1), np.zeros(1))  # "invalid value encountered in divide"
        warnings.warn("invalid value encountered in scalar divide", RuntimeWarning, stacklevel=2)
        return real(name)

    monkeypatch.setattr(loader, "load_problem", noisy)
    f = write(tmp_path, "[limits]\nv_max = 1e-300\n[path]\n" + LINE)
    code, _, err = run(capsys, "check", str(f))
    assert code == 2
    assert_one_line(err, "limits.v_max")
    code, _, err = run(capsys, "check", "paper-fig4")
    assert code == 0 and err == ""
    code, _, err = run(capsys, "--debug", "check", "paper-fig4")
    assert code == 0 and "RuntimeWarning" in err


@pytest.mark.parametrize(
    "argv, words",
    [
        (["plan", "paper-fig4", "--plot", "{tmp}/fig.xyz"], ["fig.xyz", "--plot", ".png"]),
        (["plan", "paper-fig4", "--plot", "{tmp}/fig"], ["fig", "--plot", "no suffix"]),
        (["compare", "paper-fig4", "--plot", "{tmp}/fig.jpeg"], ["--plot"]),
        (["plan", "paper-fig4", "--csv", "{tmp}/t.csv", "--dt", "0"], ["--dt"]),
        (["plan", "paper-fig4", "--csv", "{tmp}/t.csv", "--dt", "-1"], ["--dt"]),
        (["plan", "paper-fig4", "--csv", "{tmp}/t.csv", "--dt", "nan"], ["--dt"]),
        (["plan", "paper-fig4", "--csv", "{tmp}/t.csv", "--dt", "inf"], ["--dt"]),
        (["plan", "paper-fig4", "--csv", "{tmp}/t.csv", "--dt", "1e-9"], ["--dt"]),
        (["plan", "paper-fig4", "--dt", "0.1"], ["--dt", "--csv"]),
        (["simulate", "paper-fig4", "--seed", "-1"], ["--seed"]),
        (["simulate", "paper-fig4", "--caution", "1.5"], ["--caution", "none"]),
        (["simulate", "paper-fig4", "--caution", "0"], ["--caution"]),
        (["simulate", "paper-fig4", "--caution", "half"], ["--caution", "half"]),
        (["experiment", "paper-fig4", "--seed", "x"], ["--seed"]),
        (["plan", "paper-fig4", "--profile", "ruckig", "--jerk", "1e300"], ["--jerk", "inf"]),
        (["compare", "paper-fig4", "--jerk", "0"], ["--jerk"]),
        (["bench", "--only", "nosuch"], ["--only", "planning"]),
        (["simulate", "paper-fig4", "--controller", "telepathy"], ["--controller", "low", "combined"]),
        (["experiment", "paper-fig4", "--out", "{tmp}/a-file/out"], ["a-file"]),
        (["simulate", "paper-fig4", "--csv", "{tmp}/no-such-dir/x.csv"], ["cannot write"]),
    ],
)
def test_bad_options_are_one_line_exit_2_before_any_work(tmp_path, capsys, monkeypatch, argv, words):
    import planmpc.loader as loader

    (tmp_path / "a-file").write_text("")
    monkeypatch.setattr(loader, "load_problem", lambda *a: pytest.fail("work started before the options were checked"))
    code, out, err = run(capsys, *[a.format(tmp=tmp_path) for a in argv])
    assert code == 2 and out == ""
    assert_one_line(err, "planmpc: error:", *words)
    assert not (tmp_path / "fig").exists() and not (tmp_path / "fig.png").exists()


def test_a_csv_that_would_be_too_long_is_bad_input_before_it_is_written(tmp_path, capsys):
    f = write(tmp_path, "[limits]\nv_max = 0.01\n[path]\n" + LINE.replace("3.0", "5000.0"))
    code, _, err = run(capsys, "plan", str(f), "--csv", str(tmp_path / "t.csv"), "--dt", "0.0001")
    assert code == 2
    assert_one_line(err, "--dt", "rows")
    assert not (tmp_path / "t.csv").exists()


def test_an_unwritable_experiment_directory_fails_before_the_runs(tmp_path, capsys, monkeypatch):
    import planmpc.experiment as experiment

    monkeypatch.setattr(experiment, "run_experiment", lambda *a, **k: pytest.fail("ran before checking --out"))
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    code, _, err = run(capsys, "experiment", "paper-fig4", "--out", str(tmp_path / "other"))
    assert code == 2
    assert_one_line(err, "other", "notes.txt", "--out")
    assert (tmp_path / "other" / "notes.txt").read_text() == "mine"


def test_a_heavy_load_that_lifts_a_wheel_is_infeasible_with_a_consistent_reason(tmp_path, capsys):
    f = write(
        tmp_path,
        "[path]\n" + LINE.replace("3.0", "6.0")
        + "[[loads]]\nmass = 400.0\nposition = [0.1, 0.6, 0.3]\nat_s = 2.0\n[sim]\nload_pickup = \"at_rest\"\n",
    )
    for command in (["plan", "--profile", "optimal"], ["compare"]):
        code, _, err = run(capsys, command[0], str(f), *command[1:])
        assert code == 3
        line = assert_one_line(err, "planmpc: infeasible:", "from s = 2 m", "440 kg", "friction", "even at standstill")
        assert "at most 0 m/s" not in line and "cannot be brought down" not in line


def test_the_problem_format_lists_every_range():
    from planmpc.ranges import RANGES

    text = (Path(__file__).resolve().parents[1] / "docs" / "problem-format.md").read_text()
    table = text.split("## Ranges and limits", 1)[1].split("\n## ", 1)[0]
    rows = dict((k, (u.strip(), r.strip())) for k, u, r in __import__("re").findall(r"^\| `([^`]+)` \|([^|]*)\|([^|]*)\|$", table, flags=8))
    assert set(rows) == set(RANGES)
    for key, rng in RANGES.items():
        assert rows[key] == (rng.unit, rng.doc()), key


def test_every_range_is_enforced_at_both_ends(tmp_path, capsys):
    """Each ranged key of a problem file, just outside its range, is reported with its key and range."""
    from planmpc.ranges import RANGES

    templates = {
        "robot": "[robot]\n{k} = {v}\n[path]\n" + LINE,
        "robot.motor": "[robot.motor]\n{k} = {v}\n[path]\n" + LINE,
        "robot.tyre": "[robot.tyre]\n{k} = {v}\n[path]\n" + LINE,
        "limits": "[limits]\n{k} = {v}\n[path]\n" + LINE,
        "path": "[path]\n{k} = {v}\n" + LINE,
        "surface": "[surface]\n{k} = {v}\n[path]\n" + LINE,
        "sim": "[sim]\n{k} = {v}\n[path]\n" + LINE,
        "sensors": "[sensors]\n{k} = {v}\n[path]\n" + LINE,
    }
    checked = 0
    for key, rng in RANGES.items():
        table, _, name = key.rpartition(".")
        if table not in templates or name in ("start", "waypoints", "corner_radius", "leg_v_max", "corner_v_max"):
            continue
        for value in (rng.hi * 1.5 + 1, rng.lo - abs(rng.lo) * 0.5 - 1e-3 if rng.lo > 0 else rng.lo - 1.0):
            if name == "max_step" and value > 0.1:
                continue  # capped by control_period first
            f = write(tmp_path, templates[table].format(k=name, v=repr(float(value))))
            code, _, err = run(capsys, "check", str(f))
            assert code == 2, (key, value, err)
            assert_one_line(err, key)
            checked += 1
    assert checked > 60
