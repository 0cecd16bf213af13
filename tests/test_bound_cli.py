"""``planmpc bound``: JSON keys, text, figure, exit codes."""

from __future__ import annotations

import json
from pathlib import Path

from planmpc.cli import main

from .problems import S_CURVE_ICE

RESULT_KEYS = {"kind", "status", "value", "s_start", "s_end", "entry_speed", "solve_ms", "build_ms", "iterations", "intervals", "message", "info"}


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def _one_patch(tmp_path: Path) -> Path:
    """The planners' S-curve fixture with its first icy arc only."""
    text = S_CURVE_ICE.read_text().split("[[surface.patches]]")
    file = tmp_path / "one-arc.toml"
    file.write_text(text[0] + "[[surface.patches]]" + text[1])
    return file


def test_bound_json_text_and_figure(tmp_path, capsys):
    problem = _one_patch(tmp_path)
    plot = tmp_path / "bound.png"
    code, out, err = run(capsys, "bound", str(problem), "--ds", "0.1", "--json", "--plot", str(plot))
    assert code == 0, err
    data = json.loads(out)
    assert data["problem"] == "s-curve-ice"
    for kind in ("robot", "pointmass"):
        assert RESULT_KEYS <= data[kind].keys()
        assert data[kind]["status"] == "solved"
        assert data[kind]["value"] > 0.01
        assert data[kind]["s_start"] == 5.0
    assert data["options"]["sideslip"] == "free"
    assert "[bound]" in err  # progress on stderr
    assert plot.stat().st_size > 10_000
    code, out, _ = run(capsys, "bound", str(problem), "--ds", "0.1")
    assert code == 0
    assert "robot bound:" in out and "point-mass bound:" in out and "cornering capacity" in out


def test_bound_without_patch_is_null(capsys):
    code, out, err = run(capsys, "bound", "paper-fig4", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["robot"]["status"] == "no_patch" and data["robot"]["value"] is None


def test_bound_bad_input_is_one_line_exit_2(capsys):
    for argv in (["nope"], ["paper-course", "--ds", "0"], ["paper-course", "--sideslip", "skate"], ["paper-course", "--windows", "all"]):
        code, out, err = run(capsys, "bound", *argv)
        assert code == 2
        assert out == ""
        assert err.count("\n") == 1 and err.startswith("planmpc: error:")


def test_failed_solve_exits_3_with_the_reason_after_the_json(tmp_path, capsys, monkeypatch):
    import planmpc.clairvoyant as cv
    from planmpc.clairvoyant import BoundResult, BoundStatus

    monkeypatch.setattr(cv, "clairvoyant_bound", lambda problem, **kw: BoundResult("robot", BoundStatus.FAILED, message="ipopt: Maximum_Iterations_Exceeded"))
    code, out, err = run(capsys, "bound", str(_one_patch(tmp_path)), "--ds", "0.2", "--json")
    assert code == 3
    assert json.loads(out)["robot"]["status"] == "failed"
    assert "Maximum_Iterations_Exceeded" in err.splitlines()[-1]
