"""The family census counts what the scenarios' params say."""

from __future__ import annotations

import json

from planmpc.scenarios import load_family
from planmpc.scenarios.census import census, main


def test_census_counts_the_params():
    family = load_family("mixed")
    counts = census(family, range(15))
    scenarios = [family.scenario(i) for i in range(15)]
    assert counts["scenarios"] == 15 and sum(counts["courses"].values()) == 15
    assert sum(counts["patches"].values()) == sum(len(s.params["patches"]) for s in scenarios)
    assert sum(counts["loads"].values()) == sum(len(s.problem.loads) for s in scenarios)
    assert counts["moving_ends"] == sum(s.problem.v_start > 0 or s.problem.v_end > 0 for s in scenarios)
    lo, hi = counts["length"]
    assert lo == min(s.problem.path.length for s in scenarios) and hi == max(s.problem.path.length for s in scenarios)


def test_census_command(capsys):
    assert main(["ice-on-curves", "5"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["family"] == "ice-on-curves" and out["scenarios"] == 5 and sum(out["patches"].values()) == 5
    assert main([]) == 2
