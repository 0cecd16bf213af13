"""Benchmark ratios judged against a baseline: a planted 3x slowdown fails, noise does not."""

from __future__ import annotations

import json

import pytest

from planmpc.benchmarks.harness import BenchResult
from planmpc.benchmarks.regression import MAX_SLOWDOWN, Verdict, compare_ratios, format_changes, load_ratios, ratios_of, regressed
from planmpc.cli import main
from planmpc.errors import InputError

BASE = {"RTI / Opti": 0.012, "fast / exact": 0.06, "compiled / VM": 0.13}


def test_a_planted_threefold_slowdown_regresses_and_noise_does_not():
    now = {"RTI / Opti": 0.012 * 3.0, "fast / exact": 0.06 * 1.6, "compiled / VM": 0.13 / 1.4}
    changes = {c.name: c for c in compare_ratios(now, BASE)}
    assert changes["RTI / Opti"].verdict is Verdict.REGRESSED and changes["RTI / Opti"].change == pytest.approx(3.0)
    assert changes["fast / exact"].verdict is Verdict.OK and changes["compiled / VM"].verdict is Verdict.OK
    assert [c.name for c in regressed(changes.values())] == ["RTI / Opti"]
    table = format_changes(list(changes.values()))
    assert "| RTI / Opti | 0.012 | 0.036 | 3.00x | regressed |" in table
    assert f"1 of 3 ratios regressed by more than {MAX_SLOWDOWN:g}x: RTI / Opti" in table


def test_new_missing_and_much_faster_entries():
    changes = {c.name: c for c in compare_ratios({"RTI / Opti": 0.004, "new one": 1.0}, {"RTI / Opti": 0.012, "gone": 0.5})}
    assert changes["RTI / Opti"].verdict is Verdict.FASTER
    assert changes["new one"].verdict is Verdict.NEW and changes["gone"].verdict is Verdict.MISSING
    assert not regressed(changes.values())


def test_only_entries_with_a_ratio_are_judged():
    results = [BenchResult("base", 10.0, 12.0, 5), BenchResult("entry", 1.0, 1.2, 5, "base", 0.1)]
    assert ratios_of(results) == {"entry": 0.1}


def _bench_json(path, ratios):
    path.write_text(json.dumps({"quick": True, "benchmarks": [
        {"name": n, "median_ms": r, "p95_ms": r, "runs": 5, "baseline": "b", "ratio": r, "note": ""} for n, r in ratios.items()
    ]}))
    return str(path)


def test_the_command_fails_on_a_planted_slowdown_and_passes_otherwise(tmp_path, capsys):
    saved = _bench_json(tmp_path / "before.json", BASE)
    baseline = tmp_path / "baseline.json"
    assert main(["-q", "bench", "--results", saved, "--save-baseline", str(baseline)]) == 0
    doc = json.loads(baseline.read_text())
    assert doc["ratios"] == dict(sorted(BASE.items())) and doc["max_slowdown"] == MAX_SLOWDOWN
    same = _bench_json(tmp_path / "same.json", {k: v * 1.3 for k, v in BASE.items()})
    assert main(["-q", "bench", "--results", same, "--compare", str(baseline)]) == 0
    slow = _bench_json(tmp_path / "slow.json", {**BASE, "RTI / Opti": 3.0 * BASE["RTI / Opti"]})
    capsys.readouterr()
    assert main(["-q", "bench", "--results", slow, "--compare", str(baseline)]) == 4
    out = capsys.readouterr().out
    assert "| RTI / Opti | 0.012 | 0.036 | 3.00x | regressed |" in out
    assert main(["-q", "bench", "--results", slow, "--compare", str(baseline), "--max-slowdown", "4"]) == 0
    # JSON: the comparison beside the results
    capsys.readouterr()
    assert main(["-q", "bench", "--results", slow, "--compare", str(baseline), "--json"]) == 4
    data = json.loads(capsys.readouterr().out)
    assert {c["name"]: c["verdict"] for c in data["comparison"]}["RTI / Opti"] == "regressed"
    # an entry of the baseline that the run lacks fails too
    partial = _bench_json(tmp_path / "partial.json", {"RTI / Opti": 0.012})
    assert main(["-q", "bench", "--results", partial, "--compare", str(baseline)]) == 4


def test_bad_baselines_are_input_errors(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    with pytest.raises(InputError, match="invalid JSON"):
        load_ratios(bad)
    bad.write_text(json.dumps({"ratios": {"x": "fast"}}))
    with pytest.raises(InputError, match="ratios.x: expected a positive ratio"):
        load_ratios(bad)
    assert main(["-q", "bench", "--compare", str(tmp_path / "none.json")]) == 2
    assert main(["-q", "bench", "--compare", str(bad), "--max-slowdown", "0.5"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 2 and "none.json" in err
    # a saved run whose entry lacks its times: one line naming the entry, not an internal error
    broken = tmp_path / "broken.json"
    broken.write_text(json.dumps({"quick": True, "benchmarks": [{"name": "x", "ratio": 0.5}]}))
    assert main(["-q", "bench", "--results", str(broken)]) == 2
    assert "broken.json: benchmarks[0]: expected an object with name" in capsys.readouterr().err


def test_the_committed_baseline_loads():
    from pathlib import Path

    ratios, doc = load_ratios(Path(__file__).resolve().parents[1] / "benchmarks" / "baseline.json")
    assert doc["quick"] is True and ratios and all(r > 0 for r in ratios.values())
