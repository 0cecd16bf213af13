"""Floor friction along the path: a default mu and patches over arc-length intervals.

A patch covers the world points whose nearest point on the *nominal* path lies
in its arc-length interval, so a robot that leaves the path still meets the
patch (problem-format contract). Later patches override earlier ones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .geometry import Path

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Patch:
    """Friction ``mu`` on the arc-length interval [s_start, s_end) (m)."""

    s_start: float
    s_end: float
    mu: float


@dataclass(frozen=True)
class Surface:
    """Default friction coefficient ``mu`` and the ``patches`` that override it."""

    mu: float = 0.8
    patches: tuple[Patch, ...] = ()

    def mu_at_s(self, s: ArrayLike) -> FloatArray:
        """Friction coefficient at arc lengths ``s`` (m), same shape as ``s``."""
        s = np.asarray(s, dtype=float)
        mu = np.full(s.shape, self.mu)
        for patch in self.patches:
            mu = np.where((s >= patch.s_start) & (s < patch.s_end), patch.mu, mu)
        return mu

    def mu_at_points(
        self, path: Path, points: ArrayLike, s_range: tuple[ArrayLike, ArrayLike] | None = None
    ) -> FloatArray:
        """Friction at world points (m, shape (P, 2)) via their projection onto ``path``."""
        return self.mu_at_s(path.project(points, s_range).s)

    def scaled(self, factor: float) -> Surface:
        """The same floor with every mu multiplied by ``factor`` (e.g. a controller's friction margin)."""
        return Surface(self.mu * factor, tuple(Patch(p.s_start, p.s_end, p.mu * factor) for p in self.patches))

    @property
    def mu_min(self) -> float:
        """Lowest friction coefficient anywhere."""
        return min([self.mu, *(p.mu for p in self.patches)])

    def breakpoints(self) -> list[float]:
        """Sorted arc lengths where mu may change."""
        return sorted({b for p in self.patches for b in (p.s_start, p.s_end)})


class SurfaceLookup:
    """Scalar ``Surface.mu_at_s`` (later patches override earlier ones), for the simulation loop."""

    def __init__(self, surface: Surface) -> None:
        self.mu = surface.mu
        self._patches = [(p.s_start, p.s_end, p.mu) for p in reversed(surface.patches)]

    def __call__(self, s: float) -> float:
        """Friction coefficient at arc length ``s`` (m)."""
        for s0, s1, mu in self._patches:
            if s0 <= s < s1:
                return mu
        return self.mu
