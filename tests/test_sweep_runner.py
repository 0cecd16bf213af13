"""The sweep runner: every run once, resumption, lost workers, the same results on any engine."""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from pathlib import Path

from planmpc.sweep.engine import ProcessEngine
from planmpc.sweep.runner import SweepRequest, run_sweep
from planmpc.sweep.store import RESULTS
from planmpc.sweep.tasks import RunSpec, run_one
from tests.sweep_helpers import deterministic, line, scenario, source


def _lines(directory: Path) -> list[dict]:
    return [json.loads(x) for x in (directory / RESULTS).read_text().splitlines()]


def _keys(records: list[dict]) -> list[tuple]:
    return [(r["problem"], r["controller"], r["seed"]) for r in records]


SCENARIOS = (scenario("short", line(2.0)), scenario("longer", line(4.0, v_max=1.0)))


def test_every_run_once_then_a_rerun_runs_nothing(tmp_path: Path) -> None:
    request = SweepRequest((source(*SCENARIOS),), ("low", "fixed"), (0, 2))
    first = run_sweep(request, tmp_path, workers=2, progress=False)
    assert (first.requested, first.ran, first.skipped, first.missing, first.errors) == (8, 8, 0, 0, 0)
    keys = _keys(_lines(tmp_path))
    assert sorted(keys) == sorted({(s.name, c, seed) for s in SCENARIOS for c in ("low", "fixed") for seed in (0, 1)})
    again = run_sweep(request, tmp_path, workers=2, progress=False)
    assert (again.ran, again.skipped) == (0, 8)
    assert _keys(_lines(tmp_path)) == keys
    assert len(again.records) == 8


def test_a_wider_request_runs_only_what_is_missing(tmp_path: Path) -> None:
    run_sweep(SweepRequest((source(SCENARIOS[0]),), ("low",), (0, 1)), tmp_path, workers=1, progress=False)
    wider = run_sweep(SweepRequest((source(*SCENARIOS),), ("low",), (0, 2)), tmp_path, workers=2, progress=False)
    assert (wider.skipped, wider.ran) == (1, 3)
    assert len(_lines(tmp_path)) == 4


def test_a_changed_scenario_is_run_again(tmp_path: Path) -> None:
    run_sweep(SweepRequest((source(scenario("s", line(2.0))),), ("low",)), tmp_path, workers=1, progress=False)
    changed = run_sweep(SweepRequest((source(scenario("s", line(2.5))),), ("low",)), tmp_path, workers=1, progress=False)
    assert changed.ran == 1, "same name, different problem data: a new fingerprint"
    assert len(changed.records) == 1 and changed.records[0]["result"]["time"] > 0


def test_a_killed_worker_loses_no_run_and_repeats_none(tmp_path: Path) -> None:
    many = tuple(scenario(f"s{i}", line(2.0 + 0.25 * i)) for i in range(6))
    request = SweepRequest((source(*many),), ("low", "nmpc"), (0, 1))
    engine = ProcessEngine(2)
    killed: list[int] = []

    def kill_one_worker() -> None:
        results = tmp_path / RESULTS
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (results.exists() and results.read_text().count("\n") >= 2):
            time.sleep(0.02)
        pid = next(iter(engine._pool._processes))
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    watcher = threading.Thread(target=kill_one_worker, daemon=True)
    watcher.start()
    try:
        outcome = run_sweep(request, tmp_path, engine=engine, progress=False)
    finally:
        engine.close()
    watcher.join(timeout=5)
    assert killed, "the test must have killed a worker"
    keys = _keys(_lines(tmp_path))
    assert len(keys) == len(set(keys)) == 12
    assert outcome.missing == 0 and outcome.errors == 0


def test_the_pool_gives_what_a_direct_call_gives(tmp_path: Path) -> None:
    sc = scenario("ice", line(3.0) + '[surface]\nmu = 0.8\n[[surface.patches]]\ns = [1.0, 2.0]\nmu = 0.2\n')
    request = SweepRequest((source(sc),), ("combined",), (3, 4))
    outcome = run_sweep(request, tmp_path, workers=1, progress=False)
    (record,) = outcome.records
    direct = run_one(RunSpec(sc.ref, "combined", 3))
    assert deterministic({"result": direct.result}) == deterministic({"result": record["result"]})
    assert record["seed"] == 3 and record["scenario"] == sc.params


def test_a_run_that_raises_is_recorded_not_fatal(tmp_path: Path) -> None:
    bad = scenario("bad", line(2.0))
    request = SweepRequest((source(bad),), ("low", "no-such-controller"), (0, 1))
    outcome = run_sweep(request, tmp_path, workers=1, progress=False)
    errors = [r for r in outcome.records if r["error"]]
    assert outcome.errors == 1 and len(errors) == 1
    assert errors[0]["controller"] == "no-such-controller" and errors[0]["result"] is None
    assert "unknown controller" in errors[0]["error"]
