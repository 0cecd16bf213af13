"""The command line: JSON keys of the spec, exit codes, figures."""

from __future__ import annotations

import json
import math

import pytest

from planmpc.cli import main
from planmpc.loader import PROBLEMS_DIR, load_problem
from planmpc.planning import plan_heuristic


def run_json(capsys, *argv):
    code = main([*argv, "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    return json.loads(captured.out)


def test_check_json_has_the_spec_keys(capsys):
    out = run_json(capsys, "check", "paper-fig4")
    assert out["name"] == "paper-fig4"
    assert out["length"] == pytest.approx(7 + 0.75 * math.pi / 2)
    assert [s["type"] for s in out["sections"]] == ["line", "arc", "line"]
    for sec in out["sections"]:
        assert {"type", "length", "start", "end"} <= sec.keys()
        assert len(sec["start"]) == 3 and len(sec["end"]) == 3
    arc = out["sections"][1]
    assert arc["radius"] == 0.75 and arc["turn_deg"] == pytest.approx(90.0)
    assert arc["end"] == pytest.approx([4.75, 0.75, 90.0])


def test_body_json_for_body_file_and_problem(capsys):
    out = run_json(capsys, "body", str(PROBLEMS_DIR / "bodies" / "paper-cart.toml"))
    assert out["mass"] == pytest.approx(40.0)
    assert len(out["cog"]) == 3
    assert len(out["inertia"]) == 3 and all(len(r) == 3 for r in out["inertia"])
    assert out["inertia"][2][2] == pytest.approx(2.627, rel=0.01)
    out = run_json(capsys, "body", "payload")
    assert out["mass"] == pytest.approx(40.0)
    assert [i["mass"] for i in out["intervals"]] == pytest.approx([40.0, 60.0, 40.0])


def test_problems_lists_bundled(capsys):
    assert main(["problems"]) == 0
    out = capsys.readouterr().out
    for name in ("paper-fig4", "paper-course", "warehouse", "hairpin", "payload"):
        assert name in out


def test_figures_are_written(tmp_path, capsys):
    assert main(["check", "paper-course", "--plot", str(tmp_path / "path.png")]) == 0
    assert main(["body", str(PROBLEMS_DIR / "bodies" / "paper-cart.toml"), "--plot", str(tmp_path / "body.png")]) == 0
    assert main(["body", "payload", "--plot", str(tmp_path / "robot.png")]) == 0
    for name in ("path.png", "body.png", "robot.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_unwritable_plot_is_bad_input(capsys):
    assert main(["check", "paper-fig4", "--plot", "/nonexistent-dir/x.png"]) == 2
    assert "cannot write" in capsys.readouterr().err


def test_simulate_json_csv_and_plot(tmp_path, capsys):
    csv_file, png = tmp_path / "run.csv", tmp_path / "run.png"
    out = run_json(capsys, "simulate", "paper-fig4", "--controller", "low", "--csv", str(csv_file), "--plot", str(png), "--seed", "3")
    assert {"problem", "controller", "completed", "time", "error", "slip", "mpc", "mu_estimate"} <= out.keys()
    assert out["problem"] == "paper-fig4" and out["controller"] == "low" and out["completed"] is True
    assert set(out["error"]) == {"max", "rms", "final"} and set(out["slip"]) == {"time", "events"}
    assert set(out["mpc"]) == {"solves", "median_ms", "p95_ms", "max_ms", "failures", "fallbacks"}
    assert out["mu_estimate"] is None
    header = csv_file.read_text().splitlines()[0].split(",")
    assert header[:14] == "t,x,y,heading,u,v,r,omega_r,omega_l,s_ref,error,mu,slip_r,slip_l".split(",")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    again = run_json(capsys, "simulate", "paper-fig4", "--controller", "low", "--seed", "3")
    assert again == out  # same seed, same JSON


def test_simulate_defaults_to_combined_and_is_deterministic_but_for_timings(capsys):
    first = run_json(capsys, "simulate", "paper-fig4", "--seed", "1")
    second = run_json(capsys, "simulate", "paper-fig4", "--seed", "1")
    assert first["controller"] == "combined" and first["mpc"]["solves"] > 0 and first["mu_estimate"] == 0.8
    timing = ("median_ms", "p95_ms", "max_ms")
    for run in (first, second):
        for key in timing:
            run["mpc"].pop(key)
    assert first == second  # wall-clock solve times aside, the seed fixes the run


def test_simulate_bad_input_is_one_line_exit_2(capsys):
    assert main(["simulate", "paper-fig4", "--controller", "telepathy"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--controller" in err[0] and "low" in err[0]
    assert main(["simulate", "paper-fig4", "--csv", "/nonexistent-dir/x.csv"]) == 2
    assert "cannot write" in capsys.readouterr().err


def test_simulate_text_and_fixed_controller(capsys):
    assert main(["simulate", "paper-fig4", "--controller", "fixed"]) == 0
    text = capsys.readouterr().out
    assert "controller fixed" in text and "real time" in text
    plan = plan_heuristic(load_problem("paper-fig4")).trajectory.duration  # the low levels' reference
    assert f"against the plan's {plan:.2f} s" in text


def test_version_is_the_installed_package_version(capsys):
    from importlib.metadata import version

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"planmpc {version('planmpc')}"


def test_debug_and_quiet_are_accepted_after_the_command_too(tmp_path, capsys):
    for argv in (["--debug", "check", "paper-fig4"], ["check", "paper-fig4", "--debug"], ["check", "paper-fig4", "-q"]):
        assert main(argv) == 0, argv
    capsys.readouterr()
    assert main(["experiment", "paper-fig4", "--out", str(tmp_path / "a")]) == 0
    assert "[experiment]" in capsys.readouterr().err
    assert main(["experiment", "paper-fig4", "--out", str(tmp_path / "b"), "-q"]) == 0
    assert capsys.readouterr().err == ""
    assert main(["-q", "experiment", "paper-fig4", "--out", str(tmp_path / "c")]) == 0
    assert capsys.readouterr().err == ""


def test_an_internal_failure_is_one_line_and_debug_shows_the_traceback(capsys, monkeypatch):
    import planmpc.loader as loader

    monkeypatch.setattr(loader, "load_problem", lambda *a: 1 / 0)
    assert main(["check", "paper-fig4"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error: ZeroDivisionError" in err and "--debug" in err
    assert main(["check", "paper-fig4", "--debug"]) == 1
    assert "Traceback" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, hint",
    [
        (["simulate", "paper-fig4", "--controler", "low"], "did you mean --controller?"),
        (["plan", "paper-fig4", "--proflie", "ruckig"], "did you mean --profile?"),
        (["plan", "paper-fig4", "--profile", "optimla"], "did you mean 'optimal'?"),
        (["simulat", "paper-fig4"], "did you mean 'simulate'?"),
        (["simulate", "paper-fig4", "--controller", "combind"], "did you mean 'combined'?"),
    ],
)
def test_misspelt_options_get_a_did_you_mean(argv, hint, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and hint in err, err


def test_help_lists_every_choice(capsys):
    from planmpc.benchmarks import SUITE_NAMES
    from planmpc.control.registry import CONTROLLER_NAMES

    assert main(["simulate", "--help"]) == 0
    text = capsys.readouterr().out
    assert "{" + ",".join(CONTROLLER_NAMES) + "}" in text
    assert main(["bench", "--help"]) == 0
    assert "{" + ",".join(SUITE_NAMES) + "}" in capsys.readouterr().out


def test_a_misspelt_key_is_reported_before_a_missing_one(tmp_path, capsys):
    f = tmp_path / "p.toml"
    # "radious" misspelt and "turn_deg" missing: the unknown key comes first, with its suggestion
    f.write_text('[path]\n[[path.sections]]\ntype = "arc"\nradious = 1.0\n')
    assert main(["check", str(f)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "path.sections[0].radious: unknown key (did you mean 'radius'?)" in err
    f.write_text('[limts]\nv_max = 3.0\n[pth]\n')  # both tables misspelt, path missing
    assert main(["check", str(f)]) == 2
    err = capsys.readouterr().err
    assert "limts: unknown key (did you mean 'limits'?)" in err


def test_first_compile_is_announced_once(tmp_path, capsys, monkeypatch):
    import casadi as ca

    from planmpc.dynamics import compile as cc

    if cc._compiler() is None:
        pytest.skip("no C compiler on this machine")
    monkeypatch.setenv("PLANMPC_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("PLANMPC_NO_COMPILE", raising=False)
    monkeypatch.setattr(cc, "_LOADED", {})
    x = ca.SX.sym("x")
    fun = ca.Function("notice_test_fn", [x], [2 * x])
    cc.compiled(fun, "the test function", 3)
    cc.compiled(fun, "the test function", 3)
    err = capsys.readouterr().err
    assert err.startswith("[compile] compiling the test function once, about 3 s (cached for later runs")
    assert err.count("\n") == 1
    monkeypatch.setattr(cc, "_LOADED", {})
    cc.compiled(fun, "the test function", 3)  # cached: no notice
    assert capsys.readouterr().err == ""

def test_the_command_table_names_what_each_module_registers_and_one_command_builds_only_its_own():
    from planmpc.cli import COMMANDS, build_parser, named_command

    def registered(argv: list[str] | None) -> set[str]:
        return set(build_parser(argv)._subparsers._group_actions[0].choices)  # type: ignore[union-attr]

    assert registered(None) == set(COMMANDS)  # every command, as --help lists them
    for command, module in COMMANDS.items():
        assert named_command(["--debug", command, "--json"]) == command
        # only the module that registers it, with all that module's commands
        assert registered(["-q", command, "x"]) == {c for c, m in COMMANDS.items() if m == module}
    assert named_command(["paper-course"]) is None and named_command(["--version"]) is None
    assert registered([]) == registered(["plna"]) == set(COMMANDS)  # no command, an unknown one: the full list
