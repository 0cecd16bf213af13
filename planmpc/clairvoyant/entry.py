"""A run's state where its wheels touch the first patch, as an :class:`EntryState` for the bounds."""

from __future__ import annotations

import numpy as np

from ..geometry import wrap_angle
from ..problem import Problem
from ..sim.result import SimLog
from .window import EntryState, patch_span


def entry_from_run(problem: Problem, log: SimLog, s0: float | None = None) -> EntryState | None:
    """The robot's state in ``log`` when its projection on the path first reaches ``s0``.

    ``s0`` defaults to the first patch's start. Linear interpolation between the two
    log rows around the crossing (one control period apart); the offset and heading
    error are measured against the path at the projection (``s_ref``). None when the
    run never gets there (or there is no patch). The log's ``s`` column is the
    projection (``s_ref`` is where the reference is at that time).
    """
    if s0 is None:
        span = patch_span(problem)
        if span is None:
            return None
        s0 = span[0]
    s = log["s"]
    after = np.flatnonzero(s >= s0)
    if len(after) == 0:
        return None
    k = int(after[0])
    j = max(k - 1, 0)
    f = 0.0 if k == j or s[k] == s[j] else float((s0 - s[j]) / (s[k] - s[j]))

    def at(name: str) -> float:
        col = log[name]
        return float(col[j] + f * (col[k] - col[j]))

    x, y = at("x"), at("y")
    ref = problem.path.at(np.array(at("s")))
    heading = float(log["heading"][j] + f * wrap_angle(log["heading"][k] - log["heading"][j]))
    h = float(ref.heading)
    offset = -(x - float(ref.x)) * np.sin(h) + (y - float(ref.y)) * np.cos(h)
    return EntryState(
        speed=max(at("u"), 1e-3),
        yaw_rate=at("r"),
        offset=float(offset),
        heading_error=float(wrap_angle(heading - h)),
        lateral_velocity=at("v"),
    )
