"""``planmpc plan``: spec JSON keys, CSV, figure, exit 3 on infeasible problems, lean imports."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pytest

from planmpc.benchmarks.generate import problem_toml, random_problem
from planmpc.cli import main

SECTION_KEYS = {
    "type", "length", "v_cap", "a_limit", "v_entry", "v_peak", "v_exit",
    "d_accel", "d_cruise", "d_decel", "t_accel", "t_cruise", "t_decel",
}


def plan_json(capsys, *argv):
    code = main(["plan", *argv, "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out)


@pytest.mark.parametrize("profile", ["heuristic", "ruckig"])
def test_plan_json_has_the_spec_keys(capsys, profile):
    out = plan_json(capsys, "paper-fig4", "--profile", profile)
    assert {"problem", "profile", "length", "total_time", "solve_ms", "sections", "peak", "omega_steps"} <= out.keys()
    assert out["profile"] == profile and out["problem"] == "paper-fig4"
    assert len(out["sections"]) == 3
    for sec in out["sections"]:
        assert SECTION_KEYS <= sec.keys()
        assert sec["d_accel"] + sec["d_cruise"] + sec["d_decel"] == pytest.approx(sec["length"], rel=1e-6)
    assert {"v", "a", "omega", "alpha"} <= out["peak"].keys()
    assert len(out["omega_steps"]) == 2
    total = sum(s["t_accel"] + s["t_cruise"] + s["t_decel"] for s in out["sections"])
    assert total == pytest.approx(out["total_time"], rel=1e-9)


def test_jerk_inf_equals_heuristic(capsys):
    h = plan_json(capsys, "hairpin")
    r = plan_json(capsys, "hairpin", "--profile", "ruckig", "--jerk", "inf")
    assert r["total_time"] == pytest.approx(h["total_time"], rel=1e-9)
    j = plan_json(capsys, "hairpin", "--profile", "ruckig", "--jerk", "2")
    assert j["total_time"] > h["total_time"] and j["peak"]["jerk"] <= 2 + 1e-9


def test_plan_csv_and_plot(tmp_path, capsys):
    assert main(["plan", "warehouse", "--csv", str(tmp_path / "t.csv"), "--plot", str(tmp_path / "p.png")]) == 0
    rows = list(csv.DictReader((tmp_path / "t.csv").open()))
    assert float(rows[-1]["s_m"]) == pytest.approx(34.283, abs=1e-3)
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"
    assert "warehouse: heuristic profile" in capsys.readouterr().out


def test_infeasible_start_exits_3_with_reason(tmp_path, capsys):
    f = tmp_path / "fast.toml"
    f.write_text('[path]\nv_start = 2.0\n[[path.sections]]\ntype = "line"\nlength = 0.5\n')
    for profile in ("heuristic", "ruckig"):
        assert main(["plan", str(f), "--profile", profile]) == 3
        err = capsys.readouterr().err
        assert "v_start 2 m/s cannot be brought down" in err and err.count("\n") == 1


@pytest.mark.parametrize("argv", [["--jerk", "-1", "--profile", "ruckig"], ["--jerk", "abc"], ["--profile", "fastest"]])
def test_bad_options_exit_2(argv, capsys):
    assert main(["plan", "paper-fig4", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("planmpc: error: planmpc plan: argument --")


def test_jerk_without_ruckig_is_bad_input(capsys):
    assert main(["plan", "paper-fig4", "--jerk", "3"]) == 2


def test_plain_plan_imports_neither_casadi_nor_matplotlib(tmp_path):
    f = tmp_path / "r200.toml"
    f.write_text(problem_toml(random_problem(200, seed=1)))
    code = (
        "import sys, io, contextlib\n"
        "from planmpc.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    assert main(['plan', {str(f)!r}, '--json']) == 0\n"
        "print(sorted(m for m in ('casadi', 'matplotlib', 'ruckig') if m in sys.modules))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "[]"
