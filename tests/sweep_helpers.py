"""Small scenarios for the sweep tests, built from problem TOML text (no family needed)."""

from __future__ import annotations

import hashlib
import json
import tomllib
from typing import Any

from planmpc.sweep.sources import SweepScenario, SweepSource
from planmpc.sweep.tasks import ScenarioRef


def scenario(name: str, text: str, family: str = "problems") -> SweepScenario:
    """A scenario of the problem in ``text``."""
    data = tomllib.loads(text)
    fp = hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]
    patches = data.get("surface", {}).get("patches", [])
    params = {"patches": [{"where": "given", "s_start": p["s"][0], "s_end": p["s"][1], "mu": p["mu"]} for p in patches]}
    return SweepScenario(ScenarioRef(name, family, None, fp, data), params, bool(patches))


def line(length: float, v_max: float = 1.5) -> str:
    """A straight course."""
    return f"""
[limits]
v_max = {v_max}
[path]
[[path.sections]]
type = "line"
length = {length}
"""


def source(*scenarios: SweepScenario, name: str = "problems") -> SweepSource:
    """A group of scenarios."""
    return SweepSource(name, tuple(scenarios))


#: Result fields that are wall-clock times (they differ between runs of the same seed).
TIMING = ("median_ms", "p95_ms", "max_ms")


def deterministic(record: dict[str, Any]) -> dict[str, Any]:
    """A results line without its wall-clock fields."""
    out = {k: v for k, v in record.items() if k not in ("wall_s", "bound_s")}
    if out.get("result") is not None:
        result = dict(out["result"])
        result["mpc"] = {k: v for k, v in result["mpc"].items() if k not in TIMING}
        out["result"] = result
    return out
