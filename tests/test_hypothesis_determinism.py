"""Hypothesis draws the same examples whichever tests are selected (see tests/conftest.py)."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TEST = "test_profile_properties"


def examples(tmp_path: Path, name: str, selection: list[str]) -> list[str]:
    """The examples of tests/test_heuristic.py::test_profile_properties when pytest is given ``selection``."""
    store = tmp_path / name
    env = {**os.environ, "HYPOTHESIS_EXPERIMENTAL_OBSERVABILITY": "1", "HYPOTHESIS_STORAGE_DIRECTORY": str(store)}
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-o", "addopts=", "-q", "-p", "no:cacheprovider", *selection, "-k", TEST],
        cwd=ROOT, env=env, capture_output=True, text=True,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = []
    for file in sorted((store / "observed").glob("*testcases.jsonl")):
        for line in file.read_text().splitlines():
            case = json.loads(line)
            if case.get("type") == "test_case" and TEST in case.get("property", ""):
                out.append(case["representation"])
    return out


def test_examples_do_not_depend_on_the_selection(tmp_path):
    alone = examples(tmp_path, "alone", ["tests/test_heuristic.py"])
    # collecting these imports the NMPC, the simulator and the report modules before the test runs
    crowded = examples(tmp_path, "crowded", ["tests/test_nmpc.py", "tests/test_experiment.py", "tests/test_heuristic.py"])
    assert len(alone) >= 300
    digest = lambda xs: hashlib.sha1("\n".join(xs).encode()).hexdigest()  # noqa: E731
    assert digest(alone) == digest(crowded)
