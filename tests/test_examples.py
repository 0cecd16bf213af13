"""The README's "From Python" block and every script in examples/ run as written."""

from __future__ import annotations

import re
import runpy
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


def readme_python_block() -> str:
    """The first ```python block after the README's "## From Python" heading."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## From Python\n", 1)[1]
    m = re.search(r"```python\n(.*?)```", section, flags=re.S)
    assert m, "README: no python block under ## From Python"
    return m.group(1)


def test_readme_from_python_block_runs_as_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a fresh directory: out/ does not exist yet
    namespace: dict[str, object] = {}
    exec(compile(readme_python_block(), "README.md", "exec"), namespace)  # noqa: S102 - the README's own code
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(
        ["tracks.png", "wheel_speeds.png", "displacement_error.png", "speed.png", "mu_estimate.png", "metrics.md", "metrics.json", "report.md"]
    )
    assert namespace["run"].controller == "combined"  # type: ignore[attr-defined]


def test_there_is_an_example_for_each_job():
    assert {p.stem for p in EXAMPLES} >= {"plan_custom_path", "compare_profiles", "own_loop"}


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_example_runs(script, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", [str(script), str(tmp_path)] if script.stem == "plan_custom_path" else [str(script)])
    runpy.run_path(str(script), run_name="__main__")
    out = capsys.readouterr().out
    assert out.strip(), f"{script.name} printed nothing"
    if script.stem == "own_loop":
        combined = re.search(r"combined: largest distance to the path ([0-9.]+) m, ([0-9.]+) m from the goal", out)
        assert combined and float(combined.group(1)) < 0.15 and float(combined.group(2)) < 0.1, out
    if script.stem == "plan_custom_path":
        assert (tmp_path / "my-loop-optimal.csv").read_text().startswith("t_s,s_m,")
        assert "unknown key (did you mean 'corner_radius'?)" in out
    if script.stem == "errors_by_patch":
        assert all(kind in out for kind in ("before_curve", "curve_entry", "inside_curve")), out
    if script.stem == "compare_profiles":
        assert "optimal" in out and "heuristic would slip" in out
