"""Placing friction patches and loads relative to course features.

Patch placements (``where``), for a drawn length ``l``:

- ``straight``: inside a line section drawn uniformly among the lines, at a
  uniform position (a line shorter than ``l`` is covered whole);
- ``before_curve``: ending ``gap`` before a curve's entry: [entry - gap - l, entry - gap);
- ``curve_entry``: starting at the entry plus ``shift``: [entry + shift, entry + shift + l);
- ``inside_curve``: starting at ``fraction`` of the curve's length (it may run past the exit);
- ``braking_zone``: across the heuristic profile's braking stretch [b0, entry)
  into a curve, from b0 - ``extend`` to entry - ``margin``: the curve itself stays
  dry (as far as this patch goes); curves the profile does not brake for do not count;
- ``after_curve``: starting ``gap`` after a curve's exit: [exit + gap, exit + gap + l).

Every patch is clipped to [0, path length]. A placement fits a feature when
the clipped patch keeps at least ``min_length`` (and, for ``braking_zone``,
still reaches into the braking stretch); the curve is then picked among those
that fit by the patch's ``curve`` rule. Drawn distances are rounded to 1 mm
and mu to 0.001; the patch ends are then computed from the path exactly.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..planning.result import VelocityPlan
from ..problem import Problem
from .family import LoadSpec, PatchSpec
from .features import Feature, braking_stretch, curves, pick_curve, straights
from .redraw import Redraw, quantize


def place_patch(spec: PatchSpec, rng: np.random.Generator, problem: Problem, plan: VelocityPlan, key: str) -> dict[str, Any] | None:
    """Draw one patch; None when the scenario does not get it (``probability``).

    Every random number is drawn whatever the placement, so the draws after
    this patch do not depend on which placement was drawn.

    Returns
    -------
    dict or None
        The patch's params: ``where, s_start, s_end, mu, feature, feature_kind,
        rel_s, radius`` and the drawn placement value (``length``, ``gap``, ...).

    Raises
    ------
    Redraw
        When the drawn placement fits no feature of this course.
    """
    present = bool(rng.random() < spec.probability)
    where = spec.where.draw(rng)
    mu = quantize(spec.mu.draw(rng), 3, spec.mu.lo, spec.mu.hi)
    drawn = {
        name: quantize(getattr(spec, name).draw(rng), 3, getattr(spec, name).lo, getattr(spec, name).hi)
        for name in ("length", "gap", "shift", "fraction", "extend", "margin")
    }
    pick = spec.curve.draw(rng)
    u_feature, u_position = float(rng.random()), float(rng.random())
    if not present:
        return None
    path = problem.path
    total = path.length
    length = drawn["length"]

    def clip(s0: float, s1: float) -> tuple[float, float]:
        return max(s0, 0.0), min(s1, total)

    candidates: list[tuple[Feature, float, float]] = []
    extra: dict[str, float] = {}
    if where == "straight":
        lines = [f for f in straights(path) if f.length >= spec.min_length]
        if lines:
            line = lines[min(int(u_feature * len(lines)), len(lines) - 1)]
            covered = min(length, line.length)
            s0 = line.entry + u_position * (line.length - covered)
            candidates = [(line, s0, min(s0 + covered, line.exit))]
        extra = {"length": length}
    else:
        for c in curves(path):
            if where == "before_curve":
                s0, s1 = clip(c.entry - drawn["gap"] - length, c.entry - drawn["gap"])
                extra = {"length": length, "gap": drawn["gap"]}
            elif where == "curve_entry":
                s0, s1 = clip(c.entry + drawn["shift"], c.entry + drawn["shift"] + length)
                extra = {"length": length, "shift": drawn["shift"]}
            elif where == "inside_curve":
                s0, s1 = clip(c.entry + drawn["fraction"] * c.length, c.entry + drawn["fraction"] * c.length + length)
                extra = {"length": length, "fraction": drawn["fraction"]}
            elif where == "after_curve":
                s0, s1 = clip(c.exit + drawn["gap"], c.exit + drawn["gap"] + length)
                extra = {"length": length, "gap": drawn["gap"]}
            else:  # braking_zone
                stretch = braking_stretch(plan, path, c.section)
                extra = {"extend": drawn["extend"], "margin": drawn["margin"]}
                if stretch is None:
                    continue
                b0, entry = stretch
                s0, s1 = clip(b0 - drawn["extend"], entry - drawn["margin"])
                if not s1 > b0:
                    continue
                extra["brake_start"] = b0
            if s1 - s0 >= spec.min_length:
                candidates.append((c, s0, s1))
    if not candidates:
        what = "line" if where == "straight" else "curve"
        raise Redraw(
            f"{key}.where",
            f"where = {where!r} fits no {what} of this course (with {_describe_drawn(where, extra)}, "
            f"at least min_length {spec.min_length:g} m of patch on the path)",
        )
    if where == "straight":
        feature, s0, s1 = candidates[0]
    else:
        feature = pick_curve([c for c, _, _ in candidates], pick, u_feature)  # type: ignore[arg-type]
        _, s0, s1 = next(item for item in candidates if item[0] is feature)
        extra["curve"] = pick  # type: ignore[assignment]
        if where == "braking_zone":
            extra["brake_start"] = braking_stretch(plan, path, feature.section)[0]  # type: ignore[index]
    return {
        "where": where,
        "s_start": float(s0),
        "s_end": float(s1),
        "mu": mu,
        "feature": feature.section,
        "feature_kind": feature.kind,
        "rel_s": float(s0 - feature.entry),
        "radius": feature.radius,
        **extra,
    }


def _describe_drawn(where: str, extra: dict[str, float]) -> str:
    shown = {k: v for k, v in extra.items() if k != "brake_start"}
    if where == "braking_zone":
        return ", ".join([f"{k} {v:g} m" for k, v in shown.items()] + ["a braking stretch before it"])
    return ", ".join(f"{k} {v:g}" + ("" if k == "fraction" else " m") for k, v in shown.items())


def place_load(spec: LoadSpec, rng: np.random.Generator, problem: Problem, key: str) -> dict[str, Any] | None:
    """Draw one load; None when the scenario does not get it.

    Returns
    -------
    dict or None
        ``mass, position, at_s, until_s, at, feature`` (``feature``: the curve's
        section for ``at = "curve_entry"``, else None).

    Raises
    ------
    Redraw
        For ``at = "curve_entry"`` on a course without curves.
    """
    present = bool(rng.random() < spec.probability)
    mass = quantize(spec.mass.draw(rng), 1, spec.mass.lo, spec.mass.hi)
    position = [quantize(r.draw(rng), 3, r.lo, r.hi) for r in (spec.x, spec.y, spec.z)]
    at = spec.at.draw(rng)
    fraction = spec.at_fraction.draw(rng)
    pick = spec.curve.draw(rng)
    u_curve = float(rng.random())
    off = bool(rng.random() < spec.off_probability)
    off_fraction = spec.off_fraction.draw(rng)
    if not present:
        return None
    total = problem.path.length
    feature: int | None = None
    if at == "start":
        at_s = 0.0
    elif at == "along":
        at_s = quantize(fraction * total, 3, 0.0, total)
    else:
        arcs = curves(problem.path)
        if not arcs:
            raise Redraw(f"{key}.at", "at = 'curve_entry' on a course without curves")
        curve = pick_curve(arcs, pick, u_curve)  # type: ignore[arg-type]
        at_s, feature = curve.entry, curve.section
    if not at_s < total:
        raise Redraw(f"{key}.at_fraction", f"the load would go on at the end of the path ({at_s:g} m)")
    until_s = min(quantize(at_s + off_fraction * (total - at_s), 3, at_s, total), total) if off else None
    if until_s is not None and not until_s > at_s:
        until_s = None
    return {"mass": mass, "position": position, "at_s": float(at_s), "until_s": until_s, "at": at, "feature": feature}
