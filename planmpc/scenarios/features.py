"""Course features that patches and loads are placed relative to: curves, straights, braking stretches.

A *curve* is an arc section; consecutive arcs are separate curves. A
*straight* is a line section. A curve's *braking stretch* is where the
paper's heuristic profile (:func:`planmpc.planning.heuristic.plan_heuristic`)
brakes into it: the decelerating end of the section before the curve,
continued backwards through sections that decelerate over their whole length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..geometry import Arc, Path
from ..planning.result import VelocityPlan
from .family import CurvePick

#: Lengths below this (m) count as zero (a region of rounding-error length).
_EPS = 1e-9
#: Overlap (m) of a given patch and a curve below which they do not overlap.
_MIN_OVERLAP = 1e-3


@dataclass(frozen=True)
class Feature:
    """A section of the path as a place to put things.

    Attributes
    ----------
    section : index of the section in the path
    kind : "line" or "arc"
    entry, exit : arc lengths of its start and end (m)
    radius : arc radius (m), None for a line
    """

    section: int
    kind: str
    entry: float
    exit: float
    radius: float | None

    @property
    def length(self) -> float:
        """Section length (m)."""
        return self.exit - self.entry


def features(path: Path) -> list[Feature]:
    """Every section of ``path`` as a :class:`Feature`, in order."""
    bounds = path.boundaries
    out = []
    for i, section in enumerate(path.sections):
        radius = section.radius if isinstance(section, Arc) else None
        out.append(Feature(i, "arc" if radius is not None else "line", float(bounds[i]), float(bounds[i + 1]), radius))
    return out


def curves(path: Path) -> list[Feature]:
    """The arc sections of ``path``."""
    return [f for f in features(path) if f.kind == "arc"]


def straights(path: Path) -> list[Feature]:
    """The line sections of ``path``."""
    return [f for f in features(path) if f.kind == "line"]


def pick_curve(candidates: list[Feature], pick: CurvePick, u: float) -> Feature:
    """One of ``candidates`` (non-empty): ``u`` in [0, 1) chooses for "any"; ties go to the first."""
    if pick == "any":
        return candidates[min(int(u * len(candidates)), len(candidates) - 1)]
    if pick == "first":
        return candidates[0]
    if pick == "last":
        return candidates[-1]
    radii = [c.radius if c.radius is not None else math.inf for c in candidates]
    index = int(np.argmin(radii)) if pick == "sharpest" else int(np.argmax(radii))
    return candidates[index]


def braking_stretch(plan: VelocityPlan, path: Path, section: int) -> tuple[float, float] | None:
    """``(start, end)`` (m) where the heuristic profile brakes into ``section``; None if it does not.

    ``end`` is the section's entry. The stretch is the decelerating end of
    the previous section, continued backwards while a section decelerates over
    its whole length and the one before it ends decelerating.
    """
    if section == 0:
        return None
    table = plan.sections
    bounds = path.boundaries
    j = section - 1
    if table.d_decel[j] <= _EPS:
        return None
    while j > 0 and table.d_decel[j] >= table.length[j] - _EPS and table.d_decel[j - 1] > _EPS:
        j -= 1
    start = float(bounds[j + 1] - table.d_decel[j])
    return max(start, 0.0), float(bounds[section])


def self_clearance(path: Path, separation: float, spacing: float = 0.1) -> float:
    """Least distance (m) between points of ``path`` more than ``separation`` (m) apart along it.

    Sampled every ``spacing`` m at most (section ends included), so it is exact
    to within about ``spacing / 2``; ``inf`` when no two points are that far apart.
    """
    s = path.sample(spacing)
    points = path.at(s)
    best = math.inf
    step = 512  # rows per block: at most 512 x n distances at once
    for a in range(0, len(s), step):
        rows = slice(a, a + step)
        far = s[None, :] > s[rows, None] + separation
        if far.any():
            d = np.hypot(points.x[None, :] - points.x[rows, None], points.y[None, :] - points.y[rows, None])
            best = min(best, float(np.min(d[far])))
    return best


def describe_patch(path: Path, s_start: float, s_end: float) -> dict[str, Any]:
    """The curve a given patch relates to, in the terms used for generated patches.

    The curve the patch overlaps most (the first on a tie; overlaps under
    1 mm, rounding in hand-made files, do not count); else the nearest curve, by the
    distance between the patch and the curve along the path (the curve ahead
    on a tie); else none (a path without arcs).

    Returns
    -------
    dict
        ``feature`` (section index or None), ``feature_kind`` ("arc" or None),
        ``rel_s`` (s_start minus the curve's entry, m, or None), ``radius`` (m or None).
    """
    arcs = curves(path)
    if not arcs:
        return {"feature": None, "feature_kind": None, "rel_s": None, "radius": None}
    overlap = [min(c.exit, s_end) - max(c.entry, s_start) for c in arcs]
    best = int(np.argmax(overlap))

    def distance(c: Feature) -> tuple[float, int]:
        ahead = c.entry >= s_end
        return (c.entry - s_end if ahead else s_start - c.exit), 0 if ahead else 1

    chosen = arcs[best] if overlap[best] > _MIN_OVERLAP else min(arcs, key=distance)
    return {"feature": chosen.section, "feature_kind": "arc", "rel_s": s_start - chosen.entry, "radius": chosen.radius}
