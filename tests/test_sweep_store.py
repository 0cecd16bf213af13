"""The sweep store: whole lines, repair of a cut last line, one writer, no run twice."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from planmpc.errors import InputError
from planmpc.sweep.store import RESULTS, SweepStore


def _record(i: int) -> dict:
    return {"problem": f"p{i}", "fingerprint": "f", "controller": "low", "seed": 0, "result": {"x": i}}


def test_records_survive_reopening(tmp_path: Path) -> None:
    with SweepStore(tmp_path) as store:
        assert store.add_run(_record(1))
        assert store.add_run(_record(2), np.zeros((3, 2), dtype=np.float32))
        assert not store.add_run(_record(1)), "a run already there is never written again"
    with SweepStore(tmp_path) as store:
        assert store.has_run(("p1", "f", "low", 0)) and store.has_run(("p2", "f", "low", 0))
        assert SweepStore.read_track(tmp_path, ("p2", "f", "low", 0)).shape == (3, 2)
        assert SweepStore.read_track(tmp_path, ("p1", "f", "low", 0)) is None
    lines = (tmp_path / RESULTS).read_text().splitlines()
    assert [json.loads(x)["problem"] for x in lines] == ["p1", "p2"]


def test_a_cut_last_line_is_dropped_and_the_file_repaired(tmp_path: Path) -> None:
    with SweepStore(tmp_path) as store:
        store.add_run(_record(1))
    whole = (tmp_path / RESULTS).read_bytes()
    (tmp_path / RESULTS).write_bytes(whole + b'{"problem": "p2", "finger')
    with SweepStore(tmp_path) as store:
        assert store.has_run(("p1", "f", "low", 0)) and not store.has_run(("p2", "f", "low", 0))
        store.add_run(_record(3))
    assert [json.loads(x)["problem"] for x in (tmp_path / RESULTS).read_text().splitlines()] == ["p1", "p3"]


def test_a_corrupt_line_inside_the_file_is_an_input_error(tmp_path: Path) -> None:
    (tmp_path / RESULTS).write_text('{"problem": "p1"}\nnot json\n{"problem": "p2"}\n')
    with pytest.raises(InputError, match="line 2 is not JSON"):
        SweepStore(tmp_path)


def test_two_sweeps_never_write_one_directory(tmp_path: Path) -> None:
    with SweepStore(tmp_path):
        with pytest.raises(InputError, match="another sweep"):
            SweepStore(tmp_path)
    with SweepStore(tmp_path):  # released
        pass


def test_an_output_path_that_is_a_file_is_an_input_error(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("x")
    with pytest.raises(InputError, match="not a directory"):
        SweepStore(tmp_path / "f")
