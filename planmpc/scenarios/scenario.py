"""A scenario: one problem file's data, what was drawn for it, and its fingerprint.

Scenarios come from a family (:meth:`planmpc.scenarios.Family.scenario`) or
from a problem file (:func:`scenario_from_problem`, the pseudo-family
"problems"). Either way ``data`` is the problem file's TOML content, so a
scenario written out (:mod:`planmpc.scenarios.emit`) reproduces it exactly.
"""

from __future__ import annotations

import copy
import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from ..loader import parse_problem, read_toml, resolve_problem
from ..problem import Problem
from .features import curves, describe_patch

#: The pseudo-family of scenarios made from problem files.
PROBLEMS_FAMILY = "problems"


def fingerprint(data: dict[str, Any]) -> str:
    """16 hex characters of the sha256 of the canonical JSON of ``data`` (sorted keys, no spaces)."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


@dataclass(frozen=True)
class Scenario:
    """One scenario: a problem file's data and what was drawn for it.

    Attributes
    ----------
    name : ``f"{family}-{index:04d}"``, or the problem's name for the pseudo-family "problems"
    family : the family's name, or "problems"
    index : index in the family, None for a problem file
    data : the problem file's TOML content (only TOML/JSON-able values)
    params : what was drawn (JSON-able): family, index, course, mu_nominal,
        v_start, v_end, patches, loads, seeds; see docs/families.md
    fingerprint : :func:`fingerprint` of ``data``
    source : the family or problem file it came from (not compared)
    """

    name: str
    family: str
    index: int | None
    data: dict[str, Any] = field(hash=False)
    params: dict[str, Any] = field(hash=False)
    fingerprint: str
    source: str | None = field(default=None, compare=False)

    @cached_property
    def problem(self) -> Problem:
        """The validated problem (parsed from ``data`` once, then cached)."""
        return parse_problem(copy.deepcopy(self.data), Path(self.source or f"{self.name}.toml"))


def course_params(problem: Problem, kind: str, drawn: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ``course`` params: kind, what was drawn, and the counts and length of the result."""
    out: dict[str, Any] = {"kind": kind, **(drawn or {})}
    arcs = curves(problem.path)
    out.update(
        sections=len(problem.path),
        curves=len(arcs),
        length=problem.path.length,
        radii=[c.radius for c in arcs],
    )
    return out


def load_params(problem: Problem) -> list[dict[str, Any]]:
    """The ``loads`` params of a problem's loads."""
    return [
        {"mass": ld.mass, "position": list(ld.position), "at_s": ld.at_s, "until_s": ld.until_s} for ld in problem.loads
    ]


def scenario_from_problem(name_or_path: str | Path, seeds: Sequence[int] = (0,)) -> Scenario:
    """A bundled problem or a problem file as a scenario of the pseudo-family "problems".

    ``data`` is the file's TOML with a relative ``robot.body`` made absolute;
    the patches' params describe each patch by the curve it relates to
    (:func:`planmpc.scenarios.features.describe_patch`) with ``where = "given"``.

    Raises
    ------
    InputError
        When the file does not exist or is not a valid problem.
    """
    path = resolve_problem(name_or_path)
    data = read_toml(path)
    robot = data.get("robot")
    if isinstance(robot, dict) and isinstance(robot.get("body"), str):
        robot["body"] = str((path.parent / robot["body"]).resolve())
    problem = parse_problem(copy.deepcopy(data), path)
    patches = []
    for p in problem.surface.patches:
        patches.append(
            {"where": "given", "s_start": p.s_start, "s_end": p.s_end, "mu": p.mu,
             **describe_patch(problem.path, p.s_start, p.s_end)}
        )
    params = {
        "family": PROBLEMS_FAMILY,
        "index": None,
        "course": course_params(problem, "problem", {"file": str(path.resolve())}),
        "mu_nominal": problem.surface.mu,
        "v_start": problem.v_start,
        "v_end": problem.v_end,
        "patches": patches,
        "loads": load_params(problem),
        "seeds": [int(s) for s in seeds],
    }
    scenario = Scenario(problem.name, PROBLEMS_FAMILY, None, data, params, fingerprint(data), str(path))
    scenario.__dict__["problem"] = problem
    return scenario
