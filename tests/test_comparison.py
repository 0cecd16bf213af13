"""Heuristic vs ruckig vs optimal on one problem, and the table of the comparison."""

from __future__ import annotations

import pytest

from planmpc.loader import load_problem
from planmpc.planning.comparison import METHODS, compare_profiles
from planmpc.planning.constraints import CONSTRAINT_NAMES
from planmpc.report.compare_table import compare_summary, format_compare_table

from .problems import S_CURVE_ICE


def test_icy_arcs_comparison():
    cmp = compare_profiles(load_problem(S_CURVE_ICE), grid=600)
    assert list(cmp.methods) == list(METHODS) and not cmp.failures
    summary = compare_summary(cmp)
    m = summary["methods"]
    # the jerk limit costs time; traction costs more; only the optimum keeps the wheels gripping
    assert m["heuristic"]["total_time"] < m["ruckig"]["total_time"] < m["optimal"]["total_time"]
    assert m["heuristic"]["friction_use_max"] > 1.0 and m["ruckig"]["friction_use_max"] > 1.0
    assert m["optimal"]["friction_use_max"] <= 1.0 + 1e-3
    for method in METHODS:
        assert set(m[method]["violations"]) == set(CONSTRAINT_NAMES)
        assert m[method]["violations"]["friction"] == pytest.approx(max(m[method]["friction_use_max"] - 1.0, 0.0))
    table = format_compare_table(summary)
    assert table.count("\n| ") == 4  # header and three rows
    assert "| optimal | " in table and "friction excess" in table


def test_failures_name_the_method():
    from .test_optimal import icy_start

    cmp = compare_profiles(icy_start(1.5), grid=100)
    assert cmp.methods["optimal"].check is None
    assert cmp.failures == [f"optimal: {cmp.methods['optimal'].plan.message}"]
