"""The arc-length grid of the time-optimal profile.

The grid has N intervals (N + 1 nodes) and contains every piece boundary
(sections, friction patches, load events), so each interval lies in one piece
and a profile with constant acceleration per interval never straddles a
section boundary (:class:`~planmpc.planning.trajectory.Trajectory`). The N
intervals are shared out over the pieces in proportion to their lengths
(at least one each, largest remainders first), evenly spaced inside each piece.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from .pieces import Pieces

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


OptimalSolver = Literal["fast", "exact"]
#: The solvers ``plan --solver`` offers (here, not in :mod:`.optimal`, so that the command line's
#: parser can name them without importing the solvers).
OPTIMAL_SOLVERS: tuple[OptimalSolver, ...] = ("fast", "exact")
#: Default number of grid intervals (paths with more than a quarter as many pieces get :func:`auto_grid`).
DEFAULT_GRID = 1000
#: Grid intervals per piece on paths with many pieces.
INTERVALS_PER_PIECE = 4


def auto_grid(n_pieces: int) -> int:
    """The grid size used when none is given: :data:`DEFAULT_GRID`, or four intervals per piece if that is more."""
    return max(DEFAULT_GRID, INTERVALS_PER_PIECE * n_pieces)


class GridTooSmall(ValueError):
    """A grid with fewer intervals than the path has pieces."""


@dataclass(frozen=True)
class Grid:
    """Nodes and intervals of an arc-length grid.

    Attributes
    ----------
    s : node arc lengths (m), shape (N + 1,), from 0 to the path length
    piece : piece index of each interval, shape (N,)
    """

    s: FloatArray
    piece: IntArray

    @property
    def n(self) -> int:
        """Number of intervals N."""
        return len(self.piece)

    @cached_property
    def ds(self) -> FloatArray:
        """Interval lengths (m), shape (N,) (computed once, read-only)."""
        ds = np.diff(self.s)
        ds.setflags(write=False)
        return ds


def build_grid(pieces: Pieces, n: int) -> Grid:
    """A grid of ``n`` intervals over ``pieces``.

    Raises
    ------
    GridTooSmall
        If ``n`` is smaller than the number of pieces (every piece needs an interval).
    """
    m = len(pieces)
    if n < m:
        raise GridTooSmall(f"expected at least {m} grid intervals (the path has {m} pieces of constant physics), got {n}")
    lengths = pieces.length
    share = n * lengths / lengths.sum()
    count = np.maximum(1, np.floor(share).astype(int))
    # Hand out what is left by largest remainder; take back from the largest pieces if the minimum overshot.
    while count.sum() < n:
        count[np.argmax(share - count)] += 1
    while count.sum() > n:
        count[np.argmax(np.where(count > 1, count - share, -np.inf))] -= 1
    # np.linspace(a, b, k + 1)[:-1] for every piece at once: i * ((b - a) / k) + a, as linspace computes it.
    piece = np.repeat(np.arange(m), count)
    first = np.concatenate([[0], np.cumsum(count)[:-1]])
    i = np.arange(n) - first[piece]
    step = (pieces.end - pieces.start) / count
    s = np.concatenate([i * step[piece] + pieces.start[piece], [pieces.end[-1]]])
    return Grid(s=s, piece=piece)
