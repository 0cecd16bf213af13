"""``planmpc sweep`` from the command line: a small sweep of a bundled family, resumption after a kill, bad input."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from planmpc.cli import main
from planmpc.control.registry import default_plan
from planmpc.scenarios.family import load_family
from tests.sweep_helpers import deterministic

SMALL = ["sweep", "ice-on-curves", "--scenarios", "0:2", "--controllers", "nmpc,combined", "--workers", "2", "-q"]


def _lines(directory: Path) -> list[dict]:
    return [json.loads(x) for x in (directory / "results.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def small_sweep(tmp_path_factory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("sweep")
    import io
    from contextlib import redirect_stdout

    buf = io.StringIO()
    with redirect_stdout(buf):
        code = main([*SMALL, "--out", str(out), "--json"])
    assert code == 0
    return out, json.loads(buf.getvalue())


def test_a_small_sweep_writes_every_run_its_bound_the_summary_and_the_figures(small_sweep):
    out, summary = small_sweep
    lines = _lines(out)
    assert sorted((r["problem"], r["controller"]) for r in lines) == [
        (f"ice-on-curves-000{i}", c) for i in (0, 1) for c in ("combined", "nmpc")
    ]
    for r in lines:
        assert r["family"] == "ice-on-curves" and r["seed"] == 0 and r["result"]["problem"] == r["problem"]
        assert r["scenario"]["patches"] and r["bound_status"] in ("solved", "not_reached", "failed")
        if r["bound"] is not None:
            assert r["excess"] == pytest.approx(r["result"]["error"]["max"] - r["bound"])
            assert r["result"]["error"]["max"] >= r["bound"] - 1e-3, "a run beat its own bound"
            assert r["bound_entry"]["speed"] > 0
    fam = summary["families"]["ice-on-curves"]
    for c in ("nmpc", "combined"):
        cs = fam["controllers"][c]
        assert cs["runs"] == 2 and 0.0 <= cs["completed_rate"] <= 1.0
        assert set(cs["max_error"]) == {"p50", "p90", "p99", "max"}
        assert cs["max_error"]["max"] == pytest.approx(max(r["result"]["error"]["max"] for r in lines if r["controller"] == c))
    assert fam["pairs"][0]["a"] == "nmpc" and fam["pairs"][0]["cases"] == 2
    # what accuracy costs in time: each controller's completed run times, and the pair's difference per case
    times = {c: {r["problem"]: r["result"]["time"] for r in lines if r["controller"] == c and r["result"]["completed"]} for c in ("nmpc", "combined")}
    both = sorted(set(times["nmpc"]) & set(times["combined"]))
    extra = fam["pairs"][0]["a_extra_time"]
    assert both, "both controllers finish these two scenarios"
    assert extra["mean"] == pytest.approx(sum(times["nmpc"][k] - times["combined"][k] for k in both) / len(both))
    assert fam["controllers"]["nmpc"]["run_time"]["max"] == pytest.approx(max(times["nmpc"].values()))
    # how much longer than its plan each run took: the plan the NMPC controllers start from, the nominal optimum
    family = load_family("ice-on-curves")
    for r in lines:
        plan = default_plan(r["controller"], family.scenario(int(r["problem"].rsplit("-", 1)[1])).problem)
        assert r["result"]["plan_time"] == pytest.approx(plan.trajectory.duration, rel=1e-12)
        assert r["result"]["time"] > r["result"]["plan_time"]  # the NMPC ramps the yaw rate the plan steps at junctions
    over = [r["result"]["time"] / r["result"]["plan_time"] - 1 for r in lines if r["controller"] == "nmpc" and r["result"]["completed"]]
    assert fam["controllers"]["nmpc"]["time_over_plan"]["max"] == pytest.approx(max(over))
    assert "time over plan" in (out / "summary.md").read_text()
    assert summary["sweep"]["ran"] == 4 and summary["sweep"]["requested"] == 4
    assert json.loads((out / "summary.json").read_text()) == summary
    for name in ("summary.md", "max_error_cdf.png", "worst-ice-on-curves.png"):
        assert (out / name).stat().st_size > 0


def test_a_sweep_killed_halfway_and_run_again_has_every_run_exactly_once(small_sweep, tmp_path):
    reference = {(r["problem"], r["controller"]): deterministic(r) for r in _lines(small_sweep[0])}
    out = tmp_path / "killed"
    argv = [sys.executable, "-m", "planmpc", *SMALL, "--out", str(out), "--workers", "1", "--no-figures"]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    results = out / "results.jsonl"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and not (results.exists() and results.read_text().count("\n") >= 1):
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its workers, mid-run
    proc.wait(timeout=30)
    first = results.read_text().count("\n")
    assert 1 <= first < 4, "the kill must come halfway"
    assert main([*SMALL, "--out", str(out), "--no-figures"]) == 0
    again = _lines(out)
    keys = [(r["problem"], r["controller"]) for r in again]
    assert len(keys) == len(set(keys)) == 4
    assert {(r["problem"], r["controller"]): deterministic(r) for r in again} == reference


def test_emit_writes_problem_files(tmp_path):
    from planmpc.loader import load_problem
    from planmpc.scenarios import load_family

    assert main(["sweep", "ice-on-curves", "--emit", str(tmp_path), "--scenarios", "3:5", "-q"]) == 0
    files = sorted(tmp_path.glob("*.toml"))
    assert [f.name for f in files] == ["ice-on-curves-0003.toml", "ice-on-curves-0004.toml"]
    assert load_problem(files[0]) == load_family("ice-on-curves").scenario(3).problem


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["sweep", "ice-on-curvs"], "did you mean 'ice-on-curves'"),
        (["sweep", "ice-on-curves", "--seeds", "3:1"], "--seeds"),
        (["sweep", "ice-on-curves", "--controllers", "nmpc,combind"], "did you mean 'combined'"),
        (["sweep", "ice-on-curves", "--workers", "0"], "--workers"),
        (["sweep", "paper-fig4", "--emit", "x"], "--emit writes the scenarios of families"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(argv, fragment, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # relative outputs ("x") land here
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err and len(err.splitlines()) == 1
    assert list(tmp_path.iterdir()) == []  # nothing made on bad input


def test_the_results_lines_have_exactly_the_documented_keys(small_sweep):
    from tests.test_cli_contract import documented, key_paths

    doc = set(documented("sweep results.jsonl"))
    simulate = set(documented("simulate --json"))
    written: set[str] = set()
    for r in _lines(small_sweep[0]):
        for path in key_paths(r):
            top = path.split(".")[0]
            if top == "scenario" and path != "scenario":
                continue  # the family's parameters: docs/families.md
            if top == "result" and path != "result":
                assert path.removeprefix("result.") in simulate, path
                continue
            written.add(path)
    assert written == doc
