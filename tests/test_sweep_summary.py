"""The sweep summary from results lines alone: distributions, who wins where, and the runs that did not complete."""

from __future__ import annotations

from typing import Any

import pytest

from planmpc.sweep.summary import LISTED, MD_LISTED, WIN_MARGIN, pair_wins, summarise, summary_markdown


def _record(index: int, controller: str, max_error: float, *, seed: int = 0, completed: bool = True, raised: bool = False) -> dict[str, Any]:
    """A results line with what the summary reads (the rest of a real line left out)."""
    result = None if raised else {
        "completed": completed,
        "status": "completed" if completed else "timeout",
        "message": "at rest" if completed else f"not at rest in the goal by t = {20.0 + index:.2f} s",
        "time": 10.0 + index if completed else 20.0 + index,
        "plan_time": 9.0 + index,
        "error": {"max": max_error, "rms": max_error / 3, "final": 0.01 if completed else 0.5},
        "wheel_error_rms": 0.1,
        "mpc": {"solves": 10, "median_ms": 0.5, "p95_ms": 1.0, "max_ms": 2.0, "failures": 0, "fallbacks": 0},
    }
    return {
        "problem": f"fam-{index}",
        "family": "fam",
        "index": index,
        "controller": controller,
        "seed": seed,
        "bound": None,
        "excess": None,
        "result": result,
        "error": "ValueError: boom" if raised else None,
    }


def test_pairs_name_the_cases_each_wins_largest_margin_first_with_the_same_margin_as_the_shares():
    records = []
    # b is worse than a by 0.05, 0.02, 0.005 (a tie) and better by 0.03 on four scenarios.
    for i, (ea, eb) in enumerate([(0.10, 0.15), (0.10, 0.12), (0.10, 0.105), (0.10, 0.07)]):
        records += [_record(i, "a", ea), _record(i, "b", eb)]
    (pair,) = pair_wins(records, ["a", "b"])
    assert [c["run"] for c in pair["a_better_cases"]] == ["fam-0", "fam-1"]
    assert [c["by"] for c in pair["a_better_cases"]] == pytest.approx([0.05, 0.02])
    assert [c["run"] for c in pair["b_better_cases"]] == ["fam-3"]
    assert pair["b_better_cases"][0]["by"] == pytest.approx(0.03)
    assert len(pair["a_better_cases"]) == round(pair["a_wins"] * pair["cases"])
    assert len(pair["b_better_cases"]) == round(pair["b_wins"] * pair["cases"])
    assert all(c["by"] > WIN_MARGIN for c in pair["a_better_cases"] + pair["b_better_cases"])


def test_a_seed_other_than_zero_is_named_and_the_lists_are_capped():
    records = []
    for i in range(LISTED + 5):
        records += [_record(i, "a", 0.1, seed=1), _record(i, "b", 0.2 + 0.001 * i, seed=1)]
    (pair,) = pair_wins(records, ["a", "b"])
    assert pair["a_wins"] == 1.0 and len(pair["a_better_cases"]) == LISTED
    assert pair["a_better_cases"][0]["run"] == f"fam-{LISTED + 4} s1"  # the largest margin first


def test_runs_that_did_not_complete_are_listed_with_how_they_ended_and_raised_runs_too():
    records = [
        _record(0, "combined", 0.02),
        _record(1, "combined", 0.30, completed=False),
        _record(2, "combined", 0.0, raised=True),
    ]
    summary = summarise(records, ["combined"], ["fam"])
    cs = summary["families"]["fam"]["controllers"]["combined"]
    assert cs["completed_rate"] == pytest.approx(1 / 3)
    timeout, raised = cs["incomplete"]
    assert timeout == {
        "run": "fam-1",
        "status": "timeout",
        "message": "not at rest in the goal by t = 21.00 s",
        "time": 21.0,
        "plan_time": 10.0,
        "error_final": 0.5,
        "error_max": 0.30,
    }
    assert raised["run"] == "fam-2" and raised["status"] == "raised" and raised["message"] == "ValueError: boom"
    assert raised["time"] is None and raised["error_max"] is None
    text = summary_markdown(summary)
    assert "| combined | fam-1 | timeout | 21.00 / 10.00 | 0.500 | 0.300 |" in text
    assert "| combined | fam-2 | raised |" in text
    assert "fam-0 |" not in text  # a completed run is not listed


def test_the_markdown_names_where_combined_is_worse_and_counts_the_rest():
    records = []
    n = MD_LISTED + 3
    for i in range(n):
        records += [_record(i, "nmpc", 0.05), _record(i, "combined", 0.10 + 0.001 * i)]
    records += [_record(n, "nmpc", 0.20), _record(n, "combined", 0.05)]
    text = summary_markdown(summarise(records, ["nmpc", "combined"], ["fam"]))
    line = next(x for x in text.splitlines() if x.startswith("combined is worse than nmpc"))
    assert f"Worst first: fam-{n - 1} (+0.064 m)" in line
    assert line.count("(+") == MD_LISTED and line.endswith(", and 3 more.")
    assert "Runs that did not complete" not in text  # every run completed


def test_a_sweep_where_combined_is_never_worse_says_so_and_lists_nothing():
    records = [_record(0, "nmpc", 0.2), _record(0, "combined", 0.1)]
    text = summary_markdown(summarise(records, ["nmpc", "combined"], ["fam"]))
    assert "combined is never worse than nmpc by more than 1 cm on these 1 cases, and better on 100.0%." in text
    assert "Worst first" not in text
