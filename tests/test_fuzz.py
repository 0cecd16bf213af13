"""A seeded slice of the command-line fuzzer (tests/fuzz_problems.py): the exit-status contract on mutated problems."""

from __future__ import annotations

from tests.fuzz_problems import COMMANDS, fuzz, judge, make_case, toml_text


def test_a_seeded_slice_of_mutated_problems_keeps_the_contract():
    summary = fuzz(cases=40, seed=12, timeout=60.0)
    assert summary["broken_runs"] == 0, summary["broken"]
    counts = {code for per in summary["exit_codes"].values() for code in per}
    assert {"0", "2"} <= counts  # the slice reaches the planners and the validation alike
    assert summary["runs"] == 40 * len(COMMANDS)


def test_the_fuzzer_sees_a_broken_contract(tmp_path):
    """The judge is not a test that cannot fail: exit 1, two lines, or a message without the file are caught."""
    f = tmp_path / "case.toml"
    assert judge("check", f, 1, "planmpc: internal error: boom\n") == ["exit 1"]
    assert judge("check", f, 2, "warning\nplanmpc: error: case.toml: x\n") == ["2 stderr lines"]
    assert judge("check", f, 2, "planmpc: error: --grid: too small\n") == ["message does not name the file"]
    assert judge("check", f, 0, "Traceback\n") == ["stderr on success"]
    assert judge("check", f, 3, "planmpc: infeasible: x: why\n") == []


def test_cases_are_seeded_and_valid_toml_when_not_garbled(tmp_path):
    import random
    import tomllib

    sources = {"a": {"path": {"sections": [{"type": "line", "length": 3.0}]}, "limits": {"v_max": 2.0}}}
    one = [make_case(random.Random(5), sources, tmp_path, i)[0].read_text() for i in range(3)]
    two = [make_case(random.Random(5), sources, tmp_path, i)[0].read_text() for i in range(3)]
    assert one == two
    assert tomllib.loads(toml_text({"a": {"b": [1.5, float("inf")], "c": "x"}})) == {"a": {"b": [1.5, float("inf")], "c": "x"}}
