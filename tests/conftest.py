"""Shared fixtures and hypothesis settings.

Property tests are derandomised (a fixed seed per test), and their examples
must not depend on which tests are selected. Hypothesis also draws
"constants from the code under test": numbers and strings it finds in the
local modules loaded *so far* (``sys.modules``), so a selection that imports
more of planmpc (or runs after tests that do) would draw other examples.
Importing every module of planmpc and of this test package here, before any
test is collected, makes that pool the same for every selection and order
(tests/test_hypothesis_determinism.py checks it).
"""

from __future__ import annotations

import importlib
import os
import pkgutil
from pathlib import Path

from hypothesis import HealthCheck, settings

import planmpc

# Deterministic property tests: fixed seed derivation, no example database, no deadline flakiness.
settings.register_profile(
    "planmpc",
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "planmpc"))


def _import_everything() -> None:
    """Import every module of planmpc and every module of tests/, so the set of local modules is fixed."""
    for info in pkgutil.walk_packages(planmpc.__path__, prefix="planmpc."):
        if info.name in ("planmpc.__main__",):
            continue
        importlib.import_module(info.name)
    for file in sorted(Path(__file__).parent.glob("*.py")):
        if file.stem not in ("conftest", "__init__"):
            importlib.import_module(f"tests.{file.stem}")


_import_everything()
