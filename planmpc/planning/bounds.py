"""Per-section speed caps and acceleration bounds of the paper's planner (section 3).

A section's cap is ``min(limits.v_max, section v_max, omega_max R)`` (the last
only for an arc of radius R: |v kappa| <= omega_max); its acceleration bound is
``min(limits.a_max, alpha_max R)`` for an arc (|a kappa| <= alpha_max) and
``limits.a_max`` for a line. Acceleration and deceleration share the bound.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..geometry import Path
from ..problem import Limits, Problem

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SectionBounds:
    """Speed caps (m/s) and acceleration bounds (m/s^2) per section, shape (n,)."""

    v_cap: FloatArray
    a_limit: FloatArray


def section_bounds(path: Path, limits: Limits, section_v_max: Sequence[float | None] | None = None) -> SectionBounds:
    """The paper's per-section caps and acceleration bounds for ``path``."""
    kappa = np.abs(path.curvatures)
    radius = np.divide(1.0, kappa, out=np.full(kappa.shape, np.inf), where=kappa > 0)
    caps = np.minimum(limits.v_max, limits.omega_max * radius)
    if section_v_max is not None:
        given = np.array([np.inf if v is None else v for v in section_v_max], dtype=float)
        caps = np.minimum(caps, given)
    acc = np.minimum(limits.a_max, limits.alpha_max * radius)
    return SectionBounds(caps, acc)


def problem_bounds(problem: Problem) -> SectionBounds:
    """:func:`section_bounds` of a problem."""
    return section_bounds(problem.path, problem.limits, problem.section_v_max)
