"""Drawing a course: the ``[path]`` table of a problem file, and what was drawn.

Drawn lengths and radii are rounded to 1 mm and angles to 0.01 deg (within
their ranges), so emitted files read like hand-written ones; the path is
whatever the rounded values give. Every course starts at (0, 0).
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np

from ..errors import InputError
from ..geometry import fillet_waypoints
from .draws import Range
from .family import CourseSpec, LineArcCourse, ProblemCourse, WaypointCourse
from .redraw import Redraw, quantize


def _q(value: float, r: Range, digits: int = 3) -> float:
    return quantize(value, digits, r.lo, r.hi)


def _signs(rng: np.random.Generator, mode: str, count: int) -> list[float]:
    """Turn directions (+1 left, -1 right) of ``count`` turns; always draws 1 + count numbers."""
    first = 1.0 if rng.random() < 0.5 else -1.0
    each = [1.0 if u < 0.5 else -1.0 for u in rng.random(count)]
    if mode == "alternate":
        return [first * (-1.0) ** k for k in range(count)]
    if mode == "random":
        return each
    return [1.0 if mode == "left" else -1.0] * count


def draw_course(course: CourseSpec, rng: np.random.Generator, key: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """A ``[path]`` table (without speeds) and the course's params.

    Parameters
    ----------
    course
        The course generator.
    rng
        The scenario's generator.
    key
        The course's dotted key in the family file (``courses[i]``), for re-draw reasons.

    Raises
    ------
    Redraw
        When a waypoint route's fillets do not fit on its legs.
    """
    if isinstance(course, LineArcCourse):
        return _line_arc(course, rng)
    if isinstance(course, WaypointCourse):
        return _waypoints(course, rng, key)
    return _problem(course, rng)


def _line_arc(c: LineArcCourse, rng: np.random.Generator) -> tuple[dict[str, Any], dict[str, Any]]:
    n = c.curves.draw(rng)
    mode = c.turns.draw(rng)
    heading = _q(c.heading_deg.draw(rng), c.heading_deg, 2)
    signs = _signs(rng, mode, n)
    sections: list[dict[str, Any]] = [{"type": "line", "length": _q(c.lead_in.draw(rng), c.lead_in)}]
    radii, turns = [], []
    for k in range(n):
        radius = _q(c.radius.draw(rng), c.radius)
        turn = signs[k] * _q(c.turn_deg.draw(rng), c.turn_deg, 2)
        joined = bool(rng.random() < c.arc_to_arc)
        line = _q(c.line.draw(rng), c.line)
        if k > 0 and not joined:
            sections.append({"type": "line", "length": line})
        sections.append({"type": "arc", "radius": radius, "turn_deg": turn})
        radii.append(radius)
        turns.append(turn)
    sections.append({"type": "line", "length": _q(c.lead_out.draw(rng), c.lead_out)})
    table = {"start": [0.0, 0.0], "heading_deg": heading, "sections": sections}
    params = {"kind": "line-arc", "turns": mode, "radii": radii, "turn_deg": turns}
    return table, params


def _waypoints(c: WaypointCourse, rng: np.random.Generator, key: str) -> tuple[dict[str, Any], dict[str, Any]]:
    n_legs = c.legs.draw(rng)
    mode = c.turns.draw(rng)
    heading = math.radians(_q(c.heading_deg.draw(rng), c.heading_deg, 2))
    signs = _signs(rng, mode, n_legs - 1)
    x, y = 0.0, 0.0
    points = [[0.0, 0.0]]
    radii, turns = [], []
    for j in range(n_legs):
        if j > 0:
            turn = signs[j - 1] * _q(c.turn_deg.draw(rng), c.turn_deg, 2)
            radii.append(_q(c.corner_radius.draw(rng), c.corner_radius))
            turns.append(turn)
            heading += math.radians(turn)
        length = _q(c.leg_length.draw(rng), c.leg_length)
        x, y = x + length * math.cos(heading), y + length * math.sin(heading)
        points.append([round(x, 3), round(y, 3)])
    try:
        fillet_waypoints(points, radii)
    except InputError as exc:
        raise Redraw(f"{key}.corner_radius", exc.message) from None
    table = {"waypoints": points, "corner_radius": radii}
    params = {"kind": "waypoints", "turns": mode, "radii": radii, "turn_deg": turns}
    return table, params


def _problem(c: ProblemCourse, rng: np.random.Generator) -> tuple[dict[str, Any], dict[str, Any]]:
    j = int(rng.integers(len(c.files)))
    return copy.deepcopy(dict(c.paths[j])), {"kind": "problems", "file": c.files[j]}
