"""Sweeps on Dask: a LocalCluster made in the test, and a scheduler with two workers started on localhost.

Both give the same per-run results as the default process pool (wall times aside).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import time
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")

from planmpc.sweep.engine import DaskEngine  # noqa: E402
from planmpc.sweep.runner import SweepRequest, run_sweep  # noqa: E402
from tests.sweep_helpers import deterministic, line, scenario, source  # noqa: E402

REQUEST = SweepRequest(
    (source(scenario("a", line(2.0)), scenario("b", line(3.0, v_max=1.0)), scenario("c", line(2.5))),),
    ("low", "nmpc"),
    (0, 2),
)


def _by_key(records) -> dict:
    return {(r["problem"], r["controller"], r["seed"]): deterministic(r) for r in records}


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("pool")
    return _by_key(run_sweep(REQUEST, out, workers=2, progress=False).records)


def test_a_local_cluster_gives_the_pool_s_results(tmp_path: Path, reference: dict) -> None:
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            outcome = run_sweep(REQUEST, tmp_path, engine=DaskEngine(client=client), progress=False)
    assert outcome.ran == 12 and outcome.missing == 0
    assert _by_key(outcome.records) == reference


def _wait_for(file: Path, timeout: float = 60.0) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if file.exists():
            try:
                return json.loads(file.read_text())
            except ValueError:
                pass
        time.sleep(0.1)
    raise TimeoutError(f"{file} did not appear")


@pytest.mark.skipif(shutil.which("dask") is None, reason="needs the dask command")
def test_a_scheduler_and_two_workers_on_localhost_give_the_pool_s_results(tmp_path: Path, reference: dict) -> None:
    info = tmp_path / "scheduler.json"
    procs = [
        subprocess.Popen(
            ["dask", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(info)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
    ]
    try:
        address = _wait_for(info)["address"]
        for _ in range(2):
            procs.append(subprocess.Popen(
                ["dask", "worker", address, "--nthreads", "1", "--no-dashboard", "--name", f"w{len(procs)}"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            ))
        with distributed.Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
            engine = DaskEngine(client=client)
            assert engine.workers == 2
            outcome = run_sweep(REQUEST, tmp_path / "out", engine=engine, progress=False)
        assert outcome.ran == 12 and outcome.missing == 0
        assert _by_key(outcome.records) == reference
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_an_unreachable_scheduler_is_an_input_error() -> None:
    from planmpc.errors import InputError

    with pytest.raises(InputError, match="--scheduler"):
        DaskEngine("tcp://127.0.0.1:1", timeout=2)
