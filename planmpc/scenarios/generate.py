"""Drawing scenario ``index`` of a family: a seeded problem file.

The generator of attempt k is ``numpy.random.default_rng([seed, index])`` for
k = 0 and ``default_rng([seed, index, k])`` after it, so the same (family
file, index) gives the same scenario in every process. An attempt is re-drawn
when it gives no valid scenario (a waypoint route whose fillets do not fit, a
nominal heuristic plan that is infeasible, a patch placement that fits no
feature, a load that puts the CoG off the wheelbase, a course that comes
closer to itself than its ``clearance``); after
:data:`MAX_ATTEMPTS` the last reason is an :class:`~planmpc.errors.InputError`
naming the family file and the key.

A draw, in order: the course (by weight), the nominal mu, the start and end
speeds, the nominal problem (no patches, no loads) and its heuristic profile,
then each patch and each load in the family's order.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..loader import parse_problem
from ..planning.heuristic import plan_heuristic
from ..problem import Problem
from .courses import draw_course
from .family import Family
from .features import self_clearance
from .placement import place_load, place_patch
from .redraw import Redraw, quantize
from .scenario import Scenario, course_params, fingerprint

#: Draws per index before the family is declared unable to give a valid scenario.
MAX_ATTEMPTS = 50


def generate_scenario(family: Family, index: int) -> Scenario:
    """Scenario ``index`` of ``family``.

    Raises
    ------
    ValueError
        For a negative or non-integer index.
    InputError
        When :data:`MAX_ATTEMPTS` draws give no valid scenario (names the key),
        or a pass-through table is malformed.
    """
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 0:
        raise ValueError(f"scenario index must be a whole number >= 0, got {index!r}")
    index = int(index)
    last: Redraw | None = None
    for attempt in range(MAX_ATTEMPTS):
        seq = [family.seed, index] if attempt == 0 else [family.seed, index, attempt]
        try:
            return _draw(family, index, attempt, np.random.default_rng(seq))
        except Redraw as why:
            last = why
    assert last is not None
    raise InputError(
        f"family {family.name!r} gives no valid scenario at index {index} in {MAX_ATTEMPTS} draws; the last: {last.message}",
        file=family.path,
        key=last.key,
    )


def _parse_path(family: Family) -> Path:
    return family.path if family.path is not None else Path(f"{family.name}.toml")


def _draw(family: Family, index: int, attempt: int, rng: np.random.Generator) -> Scenario:
    name = f"{family.name}-{index:04d}"
    weights = np.array([c.weight for c in family.courses])
    k = int(np.searchsorted(np.cumsum(weights) / weights.sum(), rng.random(), side="right"))
    k = min(k, len(family.courses) - 1)
    path_table, drawn_course = draw_course(family.courses[k], rng, f"courses[{k}]")
    mu = quantize(family.mu.draw(rng), 3, family.mu.lo, family.mu.hi)
    sp = family.speeds
    moving_start = bool(rng.random() < sp.v_start_probability)
    v_start = quantize(sp.v_start.draw(rng), 2, sp.v_start.lo, sp.v_start.hi)
    moving_end = bool(rng.random() < sp.v_end_probability)
    v_end = quantize(sp.v_end.draw(rng), 2, sp.v_end.lo, sp.v_end.hi)
    v_start, v_end = (v_start if moving_start else 0.0), (v_end if moving_end else 0.0)
    path_table = {"v_start": v_start, "v_end": v_end, **path_table}

    data: dict[str, Any] = {"name": name, "description": ""}
    for key in ("robot", "limits"):
        if key in family.tables:
            data[key] = copy.deepcopy(dict(family.tables[key]))
    data["path"] = path_table
    data["surface"] = {"mu": mu}
    for key in ("sim", "sensors"):
        if key in family.tables:
            data[key] = copy.deepcopy(dict(family.tables[key]))
    source = _parse_path(family)
    nominal = parse_problem(copy.deepcopy(data), source)
    clearance = getattr(family.courses[k], "clearance", 0.0)
    if clearance > 0:
        gap = self_clearance(nominal.path, math.pi * clearance, spacing=min(0.1, clearance / 4.0))
        if gap < clearance:
            raise Redraw(f"courses[{k}].clearance", f"the course comes within {gap:.3g} m of itself")
    plan = plan_heuristic(nominal)
    if not plan.ok:
        raise Redraw("speeds" if (v_start or v_end) else f"courses[{k}]", f"the nominal heuristic plan is {plan.status.value}: {plan.message}")

    patches = []
    for j, spec in enumerate(family.patches):
        placed = place_patch(spec, rng, nominal, plan, f"surface.patches[{j}]")
        if placed is not None:
            patches.append(placed)
    loads = []
    for j, load_spec in enumerate(family.loads):
        placed_load = place_load(load_spec, rng, nominal, f"loads[{j}]")
        if placed_load is not None:
            loads.append((j, placed_load))

    if patches:
        data["surface"]["patches"] = [{"s": [p["s_start"], p["s_end"]], "mu": p["mu"]} for p in patches]
    if loads:
        data["loads"] = [
            {"mass": ld["mass"], "position": ld["position"], "at_s": ld["at_s"],
             **({} if ld["until_s"] is None else {"until_s": ld["until_s"]})}
            for _, ld in loads
        ]
    data["description"] = _describe(family, index, drawn_course, nominal, patches, [ld for _, ld in loads])
    problem = parse_problem(copy.deepcopy(data), source)
    _check_cog(problem, loads)

    params = {
        "family": family.name,
        "index": index,
        "course": course_params(nominal, drawn_course.pop("kind"), drawn_course),
        "mu_nominal": mu,
        "v_start": v_start,
        "v_end": v_end,
        "patches": patches,
        "loads": [ld for _, ld in loads],
        "seeds": list(family.seeds),
        "attempt": attempt,
    }
    scenario = Scenario(name, family.name, index, data, params, fingerprint(data), str(source))
    scenario.__dict__["problem"] = problem
    return scenario


def _check_cog(problem: Problem, loads: list[tuple[int, dict[str, Any]]]) -> None:
    """Re-draw when a load puts the CoG behind the driven axle or ahead of the castor."""
    wheelbase = problem.robot.wheelbase
    for j, ld in loads:
        x = problem.mass_properties_at(ld["at_s"]).cog[0]
        if not 0.0 < x < wheelbase:
            raise Redraw(
                f"loads[{j}].x",
                f"the load puts the CoG at x = {x:.4g} m, off the wheelbase (0, {wheelbase:g}) m",
            )


def _describe(
    family: Family, index: int, course: dict[str, Any], problem: Problem, patches: list[dict[str, Any]],
    loads: list[dict[str, Any]],
) -> str:
    """One line for ``planmpc problems``/``check``: the course, the patches, the loads."""
    arcs = sum(1 for s in problem.path.sections if s.kind == "arc")
    parts = [f"{family.name} #{index}: {course['kind']} course, {problem.path.length:.1f} m, {arcs} curves"]
    for p in patches:
        at = f"section {p['feature']}" if p["feature"] is not None else "the path"
        parts.append(f"mu {p['mu']:g} {p['where'].replace('_', ' ')} ({at})")
    for ld in loads:
        off = f" off at {ld['until_s']:.1f} m" if ld["until_s"] is not None else ""
        parts.append(f"{ld['mass']:g} kg on at {ld['at_s']:.1f} m{off}")
    return "; ".join(parts)
