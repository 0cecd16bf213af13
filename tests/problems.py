"""Small problems for the plant and controller tests, built from TOML text."""

from __future__ import annotations

import tomllib
from pathlib import Path

from planmpc.loader import parse_problem
from planmpc.problem import Problem


def problem_from_toml(text: str, name: str = "test") -> Problem:
    """A validated problem from TOML text (as if read from ``<name>.toml``)."""
    return parse_problem(tomllib.loads(text), Path(f"{name}.toml"))


def straight(length: float = 8.0, mu: float = 0.8, extra: str = "") -> Problem:
    """A straight line on a uniform floor."""
    return problem_from_toml(
        f"""
name = "straight"
[path]
[[path.sections]]
type = "line"
length = {length}
[surface]
mu = {mu}
{extra}
""",
        "straight",
    )


#: A fixed planners' fixture: an S-curve whose arcs, taken at 2 m/s, are icy (the first icy-arcs geometry).
S_CURVE_ICE = Path(__file__).parent / "data" / "s-curve-ice.toml"


def s_curve_on_ice(seed: int, where: str | None = None) -> Problem:
    """A random S-curve (lead-in line, two opposite arcs with a line between, run-out line) with one ice patch.

    The patch (mu 0.15-0.3, 1-3 m) starts at the first or second arc's entry, inside it, or ends
    0.5-1.5 m before it (``where``: "entry", "inside", "before"; drawn when None). Seeded, deterministic.
    """
    import numpy as np

    rng = np.random.default_rng([2026, seed])
    lead, mid, out = float(rng.uniform(3.0, 5.0)), float(rng.uniform(1.5, 4.0)), 4.0
    r1, r2 = (float(x) for x in rng.uniform(0.8, 3.0, size=2))
    t1, t2 = (float(x) for x in rng.uniform(45.0, 150.0, size=2))
    sign = float(rng.choice([-1.0, 1.0]))
    arcs = [(lead, r1, t1), (lead + r1 * np.radians(t1) + mid, r2, t2)]
    which = int(rng.integers(0, 2))
    entry, radius, turn = arcs[which]
    where = where or str(rng.choice(["entry", "inside", "before"]))
    length = float(rng.uniform(1.0, 3.0))
    if where == "entry":
        s0 = float(entry)
    elif where == "inside":
        s0 = float(entry + rng.uniform(0.2, 0.6) * radius * np.radians(turn))
    else:
        s0 = float(max(entry - rng.uniform(0.5, 1.5) - length, 0.5))
    mu = float(rng.uniform(0.15, 0.3))
    return problem_from_toml(
        f"""
name = "s-curve-{seed}"
[path]
[[path.sections]]
type = "line"
length = {lead!r}
[[path.sections]]
type = "arc"
radius = {r1!r}
turn_deg = {sign * t1!r}
[[path.sections]]
type = "line"
length = {mid!r}
[[path.sections]]
type = "arc"
radius = {r2!r}
turn_deg = {-sign * t2!r}
[[path.sections]]
type = "line"
length = {out!r}
[surface]
mu = 0.8
[[surface.patches]]
s = [{s0!r}, {s0 + length!r}]
mu = {mu!r}
""",
        f"s-curve-{seed}",
    )
