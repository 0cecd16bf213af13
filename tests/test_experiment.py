"""``planmpc experiment``: three runs, the friction check, figures, tables and the report."""

from __future__ import annotations

import json

from planmpc.cli import main
from planmpc.experiment import experiment_metrics, metrics_table, patch_estimates, run_experiment
from planmpc.loader import load_problem


def test_experiment_writes_everything(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["experiment", "paper-fig4", "--out", str(out)]) == 0
    printed = capsys.readouterr()
    assert "| low |" in printed.out and "| combined |" in printed.out
    assert "[experiment]" in printed.err  # progress on stderr
    for name in ("tracks.png", "wheel_speeds.png", "displacement_error.png", "speed.png", "mu_estimate.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000, name
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics["controllers"]) == {"low", "nmpc", "combined"}
    for run in metrics["controllers"].values():
        assert {"completed", "time", "error", "slip", "mpc", "mu_estimate"} <= run.keys()
    report = (out / "report.md").read_text()
    assert "![" in report and "planmpc experiment" in report


def test_metrics_and_patch_check_without_patches():
    problem = load_problem("paper-fig4")
    result = run_experiment(problem, controllers=("low", "combined"))
    assert result.patches == ()  # a dry floor has no patch to judge
    table = metrics_table(result)
    assert table.count("\n") == 3  # header, rule, two rows
    m = experiment_metrics(result)
    assert m["low_over_combined_max_error"] > 0
    assert patch_estimates(problem, result.runs["low"].log) == () and result.runs["low"].mu_patches == ()  # the low level has no friction estimate
