"""``planmpc compare`` and ``plan --profile optimal``: spec keys, table, figure, exit codes, lean imports."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from planmpc.cli import main
from planmpc.loader import load_problem

METHOD_KEYS = {"total_time", "solve_ms", "friction_use_max", "violations"}


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_compare_json_has_the_spec_keys(capsys):
    code, out, err = run(capsys, "compare", "paper-course", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["problem"] == "paper-course"
    assert set(data["methods"]) == {"heuristic", "ruckig", "optimal"}
    for m in data["methods"].values():
        assert METHOD_KEYS <= m.keys()
        assert all(math.isfinite(x) for x in (m["total_time"], m["solve_ms"], m["friction_use_max"]))
        assert all(math.isfinite(x) and x >= 0 for x in m["violations"].values())
    # the wet and oily patches bind the optimum at exactly the friction limit; the heuristic overshoots it (README: 1.60)
    assert data["methods"]["optimal"]["friction_use_max"] == pytest.approx(1.0, abs=1e-6)
    assert data["methods"]["heuristic"]["friction_use_max"] == pytest.approx(1.596, abs=0.005)


def test_compare_json_with_an_infinite_jerk_is_valid_json(capsys):
    code, out, err = run(capsys, "compare", "paper-fig4", "--jerk", "inf", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["methods"]["ruckig"]["info"]["jerk"] is None
    assert data["methods"]["ruckig"]["total_time"] == pytest.approx(data["methods"]["heuristic"]["total_time"], rel=1e-9)


def test_compare_table_and_figure(tmp_path, capsys):
    code, out, err = run(capsys, "compare", "icy-arcs", "--grid", "400", "--plot", str(tmp_path / "c.png"))
    assert code == 0, err
    assert out.startswith("icy-arcs") and "| heuristic |" in out and "| optimal |" in out
    data = (tmp_path / "c.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000


def test_compare_exact_solver(capsys):
    code, out, err = run(capsys, "compare", "hairpin", "--solver", "exact", "--grid", "300", "--json")
    assert code == 0, err
    assert json.loads(out)["methods"]["optimal"]["info"]["solver"] == "exact"


def test_infeasible_problem_exits_3_with_the_reason(tmp_path, capsys):
    f = tmp_path / "icy.toml"
    f.write_text(
        '[path]\nv_start = 1.5\n[[path.sections]]\ntype = "arc"\nradius = 1.0\nturn_deg = 90.0\n'
        '[[path.sections]]\ntype = "line"\nlength = 3.0\n[surface]\nmu = 0.15\n'
    )
    for argv in (["compare", str(f)], ["plan", str(f), "--profile", "optimal"], ["compare", str(f), "--json"]):
        code, out, err = run(capsys, *argv)
        assert code == 3 and out == ""
        assert "v_start 1.5 m/s exceeds the highest admissible speed" in err and err.count("\n") == 1


def test_plan_optimal_json(capsys):
    code, out, err = run(capsys, "plan", "icy-arcs", "--profile", "optimal", "--grid", "500", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["profile"] == "optimal" and data["info"]["grid"] == 500 and data["info"]["solver"] == "fast"
    assert len(data["sections"]) == len(load_problem("icy-arcs").path)
    total = sum(s["t_accel"] + s["t_cruise"] + s["t_decel"] for s in data["sections"])
    assert total == pytest.approx(data["total_time"], rel=1e-9)


@pytest.mark.parametrize(
    "argv",
    [
        ["plan", "paper-fig4", "--grid", "100"],
        ["plan", "paper-fig4", "--profile", "ruckig", "--solver", "exact"],
        ["plan", "paper-fig4", "--profile", "optimal", "--jerk", "2"],
        ["plan", "paper-course", "--profile", "optimal", "--grid", "5"],
        ["compare", "paper-course", "--grid", "5"],
    ],
)
def test_option_misuse_is_bad_input(argv, capsys):
    code, out, err = run(capsys, *argv)
    assert code == 2 and err.count("\n") == 1 and "--" in err


@pytest.mark.parametrize("argv", [["--grid", "0"], ["--grid", "x"], ["--solver", "slow"]])
def test_bad_option_values_exit_2(argv, capsys):
    assert main(["compare", "paper-fig4", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("planmpc: error: planmpc compare: argument --")


def test_optimal_plan_and_compare_import_neither_casadi_nor_matplotlib():
    code = (
        "import sys, io, contextlib\n"
        "from planmpc.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['plan', 'paper-course', '--profile', 'optimal', '--json']) == 0\n"
        "    assert main(['compare', 'paper-course', '--json']) == 0\n"
        "print(sorted(m for m in ('casadi', 'matplotlib') if m in sys.modules))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "[]"
