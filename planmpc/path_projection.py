"""Fast scalar projection onto a path inside a moving window, for the simulation loop and the controllers.

:meth:`planmpc.geometry.Path.project` is exact and vectorised but costs
about 0.3 ms per call for a few points, too much once per control period.
:class:`PathTracker` does the same exact projection (lines: clamped
orthogonal projection; arcs: clamped polar angle) for one point in pure
Python, visiting only the sections that overlap the window
``[s_hint - behind, s_hint + ahead]``; tests cross-check it against
``Path.project``. The window follows the robot along paths that come back
near themselves (loops).
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from dataclasses import dataclass

from .geometry import Path

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class _Section:
    s0: float
    length: float
    x0: float
    y0: float
    h0: float
    kappa: float
    c0: float
    sn0: float


class PathTracker:
    """Nearest point of ``path`` to a world point, within a window around a hint.

    Parameters
    ----------
    path
        The nominal path.
    behind, ahead
        Window (m) behind and ahead of the hint arc length.
    """

    def __init__(self, path: Path, behind: float = 1.0, ahead: float = 1.0) -> None:
        self.path = path
        self.length = path.length
        self.behind = float(behind)
        self.ahead = float(ahead)
        self._sections = [
            _Section(float(s0), float(ln), sec.start.x, sec.start.y, float(h0), float(k), math.cos(h0), math.sin(h0))
            for sec, s0, ln, h0, k in zip(path.sections, path.boundaries[:-1], path.section_lengths, path._h0, path.curvatures)
        ]
        # Section starts and ends, both increasing: the sections overlapping a window are a run of them.
        self._starts = [sec.s0 for sec in self._sections]
        self._ends = [sec.s0 + sec.length for sec in self._sections]

    def project(self, x: float, y: float, s_hint: float) -> tuple[float, float]:
        """(s, lateral): arc length (m) of the nearest path point in the window and the signed offset (m, + left)."""
        lo = max(0.0, s_hint - self.behind)
        hi = min(self.length, s_hint + self.ahead)
        if hi < lo:
            lo = hi = min(max(s_hint, 0.0), self.length)
        best_d2 = math.inf
        best = (lo, 0.0)
        # The sections with end >= lo and start <= hi, in order (the ones the window overlaps).
        first = bisect_left(self._ends, lo)
        last = bisect_right(self._starts, hi)
        for sec in self._sections[first:last]:
            a = max(lo - sec.s0, 0.0)
            b = min(hi - sec.s0, sec.length)
            dx, dy = x - sec.x0, y - sec.y0
            c0, s0 = sec.c0, sec.sn0
            k = sec.kappa
            if k == 0.0:
                u = min(max(dx * c0 + dy * s0, a), b)
                px, py, heading = sec.x0 + u * c0, sec.y0 + u * s0, sec.h0
            else:
                rs = 1.0 / k
                cx, cy = -rs * s0, rs * c0  # centre relative to the section start
                qx, qy = dx - cx, dy - cy
                ax, ay = -cx, -cy
                phi = math.atan2(ax * qy - ay * qx, ax * qx + ay * qy) * (1.0 if k > 0 else -1.0)
                phi %= _TWO_PI
                radius = abs(rs)
                a_lo, a_hi = a / radius, b / radius
                if not (a_lo <= phi <= a_hi):
                    to_lo = (a_lo - phi) % _TWO_PI
                    to_hi = (phi - a_hi) % _TWO_PI
                    phi = a_lo if to_lo <= to_hi else a_hi
                u = phi * radius
                heading = sec.h0 + k * u
                half = 0.5 * k * u
                chord = 2.0 * math.sin(half) / k
                mid = sec.h0 + half
                px, py = sec.x0 + chord * math.cos(mid), sec.y0 + chord * math.sin(mid)
            ex, ey = x - px, y - py
            d2 = ex * ex + ey * ey
            if d2 < best_d2:
                best_d2 = d2
                d = math.sqrt(d2)
                cross = math.cos(heading) * ey - math.sin(heading) * ex
                best = (sec.s0 + u, d if cross >= 0.0 else -d)
        return best
