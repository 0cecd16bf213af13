"""The constraint interface shared by the fast and the exact time-optimal solvers, and the checker.

Every physical limit is one :class:`Constraint`. On the path pieces
(:mod:`planmpc.planning.pieces`) it answers, for squared speeds b = v^2
(m^2/s^2), which path accelerations a (m/s^2) it admits: an interval
[lo(b), hi(b)], with the slopes d lo/db and d hi/db (1/m) that the fast
solver's Newton iteration needs. Three kinds:

- :class:`SpeedCap`: b <= cap on a piece, any a (speed, yaw rate, wheel speed);
- :class:`AccelBox`: lo <= a <= hi on a piece, any b (acceleration, yaw acceleration);
- :class:`PointConstraint`: a set in (a, b) imposed at both ends of every grid
  interval (friction circles, motor current and voltage); it also writes its
  rows of the exact nonlinear program (CasADi, imported lazily).

Every constraint also measures its *usage* (demand / limit, 1 at the limit) on
a dense sampling of any trajectory (:class:`DenseState`), computed with the
project's models directly, so the checker does not trust the affine fits.

Writing a constraint
--------------------
A new limit subclasses one of the three kinds, sets ``name`` (its key in a
check's ``violations``) and takes ``(problem, pieces)`` in its constructor
(:class:`Constraint`'s own); pass the class to
``plan_optimal(..., extra_constraints=[MyLimit])`` and both solvers keep it.

- a :class:`SpeedCap` implements :meth:`Constraint.b_cap` (the cap on v^2 per
  piece, inf where none) and :meth:`Constraint.usage`;
- an :class:`AccelBox` implements :meth:`AccelBox.box` (lo, hi per piece)
  and :meth:`Constraint.usage`;
- a :class:`PointConstraint` (a set in (a, b) that depends on both) implements
  :meth:`Constraint.interval` (the admissible a at each queried b, with the
  slopes; the fast solver's Newton steps need them exact), the exact program's
  rows (:meth:`PointConstraint.nlp_params`, ``nlp_rows``, ``nlp_bounds``,
  ``nlp_screen``, ``nlp_aux_guess``; ``n_params``, ``n_aux``) and
  :meth:`Constraint.usage`; :mod:`.friction` and :mod:`.motor_limits` are
  the worked examples.

Limits are per piece (the pieces are cut where the path's physics changes,
:func:`~planmpc.planning.pieces.build_pieces`); a limit that should change
elsewhere needs a cut there. The checker relies on it too: on a segment of
constant speed it samples only the segment's ends and both sides of each
piece boundary, so a ``usage`` that varied inside a piece would be seen
only there. For example, a speed limit on one section::

    class SlowSection(SpeedCap):
        name = "slow_section"

        def b_cap(self):
            return np.where(self.pieces.section == 1, 0.5**2, np.inf)

        def usage(self, dense):
            return np.where(dense.section == 1, dense.v / 0.5, 0.0)
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import NDArray

from ...body import MassProperties
from ...problem import Problem
from ...quasistatic import WheelForces
from ..pieces import Pieces

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Which ends of an interval a caller needs (the other may be returned as +-inf).
Side = Literal["both", "lower", "upper"]

#: Added to b under square roots (m^2/s^2): keeps d sqrt(b)/db finite at rest (1e-5 m/s).
SQRT_EPS = 1e-10


@dataclass(frozen=True)
class AccelInterval:
    """Admissible path accelerations at query points; arrays of shape (M,).

    Attributes
    ----------
    lo, hi : bounds (m/s^2); lo > hi means none is admissible
    dlo, dhi : their derivatives with respect to b (1/m)
    """

    lo: FloatArray
    hi: FloatArray
    dlo: FloatArray
    dhi: FloatArray

    @staticmethod
    def unbounded(shape: tuple[int, ...]) -> AccelInterval:
        """(-inf, inf) with zero slopes."""
        z = np.zeros(shape)
        return AccelInterval(np.full(shape, -np.inf), np.full(shape, np.inf), z, z.copy())

    def intersect(self, other: AccelInterval) -> AccelInterval:
        """The intersection; slopes follow the bound that is active."""
        take_lo = other.lo > self.lo
        take_hi = other.hi < self.hi
        return AccelInterval(
            np.where(take_lo, other.lo, self.lo),
            np.where(take_hi, other.hi, self.hi),
            np.where(take_lo, other.dlo, self.dlo),
            np.where(take_hi, other.dhi, self.dhi),
        )

    @property
    def empty(self) -> NDArray[np.bool_]:
        """Where no acceleration is admissible."""
        return self.lo > self.hi


def linear_rows_interval(c: FloatArray, ca: FloatArray, cb: FloatArray) -> AccelInterval:
    """Interval of a satisfying every row ``c + ca a <= 0``; rows on axis 0, points on axis 1.

    ``c`` is the row's value at a = 0 for the query's b, ``cb`` its derivative
    with respect to b. A row with ca = 0 admits every a where c <= 0 and none
    elsewhere.
    """
    pos, neg = ca > 0, ca < 0
    # A safe denominator rather than np.errstate, whose context costs more than this arithmetic.
    den = np.where(pos | neg, ca, 1.0)
    root = -c / den
    slope = -cb / den
    hi_rows = np.where(pos, root, np.inf)
    lo_rows = np.where(neg, root, -np.inf)
    dead = (ca == 0) & (c > 0)
    hi_rows = np.where(dead, -np.inf, hi_rows)
    lo_rows = np.where(dead, np.inf, lo_rows)
    ih = np.argmin(hi_rows, axis=0)
    il = np.argmax(lo_rows, axis=0)
    cols = np.arange(c.shape[1])
    return AccelInterval(
        lo_rows[il, cols],
        hi_rows[ih, cols],
        np.where(neg[il, cols], slope[il, cols], 0.0),
        np.where(pos[ih, cols], slope[ih, cols], 0.0),
    )


@dataclass(frozen=True)
class DenseState:
    """A trajectory sampled densely, with the models evaluated; arrays of shape (K,).

    Attributes
    ----------
    problem : the problem
    s, v, a : arc length (m), speed (m/s), path acceleration (m/s^2)
    kappa : curvature of the segment each sample lies on (1/m)
    section : its path section
    mu : friction coefficient at the sample (-)
    forces : quasi-static wheel forces (:func:`planmpc.quasistatic.wheel_forces`)
    props : mass properties per sample group, with ``group`` (K,) indexing them
    torque_r, torque_l : wheel-axis torques (N m)
    """

    problem: Problem
    s: FloatArray
    v: FloatArray
    a: FloatArray
    kappa: FloatArray
    section: IntArray
    mu: FloatArray
    forces: WheelForces
    props: tuple[MassProperties, ...]
    group: IntArray
    torque_r: FloatArray
    torque_l: FloatArray


class Constraint(ABC):
    """One physical limit.

    Attributes
    ----------
    name : the key in ``violations`` (e.g. "friction")
    pieces : the path pieces it is evaluated on
    """

    name: ClassVar[str]

    def __init__(self, problem: Problem, pieces: Pieces) -> None:
        self.problem = problem
        self.pieces = pieces

    def b_cap(self) -> FloatArray:
        """Upper bound on b = v^2 (m^2/s^2) per piece, shape (P,); inf where this limit sets none."""
        return np.full(len(self.pieces), np.inf)

    @abstractmethod
    def interval(
        self,
        b: FloatArray,
        piece: IntArray,
        side: Side = "both",
        within: tuple[FloatArray, FloatArray] | None = None,
        near: tuple[FloatArray, FloatArray] | None = None,
    ) -> AccelInterval:
        """Admissible accelerations at squared speeds ``b`` (M,) on pieces ``piece`` (M,).

        ``side`` names the ends the caller needs; a constraint may skip the
        work for the other and return it unbounded. ``within`` (lo, hi), each
        (M,), says that the caller only needs ends inside [lo, hi] (it
        intersects with tighter bounds anyway): an end outside may be returned
        as unbounded. ``near`` (lo, hi), each (M,), are estimates of the ends
        (e.g. extrapolated from an evaluation at a nearby b; nan where none):
        a constraint that searches for its ends may start there. They change
        no answer beyond the search's tolerance.
        """

    @abstractmethod
    def usage(self, dense: DenseState) -> FloatArray:
        """Demand / limit at the samples, shape (K,) (1 at the limit; above 1 violated)."""


class SpeedCap(Constraint):
    """b <= cap per piece; any acceleration."""

    def interval(
        self,
        b: FloatArray,
        piece: IntArray,
        side: Side = "both",
        within: tuple[FloatArray, FloatArray] | None = None,
        near: tuple[FloatArray, FloatArray] | None = None,
    ) -> AccelInterval:
        out = AccelInterval.unbounded(np.shape(b))
        over = np.asarray(b) > self.b_cap()[piece]
        return AccelInterval(np.where(over, np.inf, out.lo), np.where(over, -np.inf, out.hi), out.dlo, out.dhi)


class AccelBox(Constraint):
    """lo <= a <= hi per piece; any speed."""

    @abstractmethod
    def box(self) -> tuple[FloatArray, FloatArray]:
        """(lo, hi) acceleration bounds per piece (m/s^2), shapes (P,)."""

    def interval(
        self,
        b: FloatArray,
        piece: IntArray,
        side: Side = "both",
        within: tuple[FloatArray, FloatArray] | None = None,
        near: tuple[FloatArray, FloatArray] | None = None,
    ) -> AccelInterval:
        lo, hi = self.box()
        z = np.zeros(np.shape(b))
        return AccelInterval(lo[piece] + z, hi[piece] + z, z, z.copy())


@dataclass(frozen=True)
class NlpPoints:
    """Symbols of the exact program at its M = 2N constraint points (both ends of each grid interval).

    Attributes
    ----------
    a, b, sqrt_b : CasADi column vectors (M, 1): the interval's acceleration, b at the point, sqrt(b + eps)
    params : CasADi matrix (M, n_params) of this constraint's parameters
    aux : CasADi matrix (M, n_aux) of this constraint's auxiliary variables
    """

    a: Any
    b: Any
    sqrt_b: Any
    params: Any
    aux: Any


class PointConstraint(Constraint):
    """A limit on (a, b) imposed at both ends of every grid interval, also in the exact program.

    Convexity in (a, b) at fixed piece makes the two end checks cover the whole
    interval (a is constant and b linear on it) for the limits that are convex;
    each subclass says which of its sides are.
    """

    #: Parameters per point of the exact program.
    n_params: ClassVar[int]
    #: Auxiliary variables per point (e.g. the split of the lateral force).
    n_aux: ClassVar[int] = 0

    @abstractmethod
    def nlp_params(self, piece: IntArray, still: NDArray[np.bool_] | None = None) -> FloatArray:
        """Numeric parameters at points on pieces ``piece`` (M,), shape (M, n_params).

        ``still`` (M,) marks points held at standstill (b fixed to 0), where a
        limit may use its standstill model.
        """

    @abstractmethod
    def nlp_rows(self, pts: NlpPoints) -> Sequence[Any]:
        """CasADi row expressions, each (M, 1); their bounds come from :meth:`nlp_bounds`."""

    @abstractmethod
    def nlp_bounds(self, piece: IntArray) -> Sequence[tuple[FloatArray, FloatArray]]:
        """(lower, upper) bounds of each row of :meth:`nlp_rows`, each of shape (M,)."""

    @abstractmethod
    def nlp_screen(
        self, a_lo: FloatArray, a_hi: FloatArray, b_hi: FloatArray, piece: IntArray
    ) -> tuple[NDArray[np.bool_], tuple[bool, ...]]:
        """Where this limit can bind inside the box a in [a_lo, a_hi], b in [0, b_hi] (each (M,)).

        Returns the points that need the rows (M,) and, per row of
        :meth:`nlp_rows`, whether it is needed at all. Rows that cannot bind
        inside the box are redundant: the other constraints keep every
        solution there. Must be conservative (True when unsure).
        """

    def nlp_aux_guess(self, a: FloatArray, b: FloatArray, piece: IntArray) -> FloatArray:
        """Initial auxiliary variables, shape (M, n_aux)."""
        return np.zeros((len(piece), self.n_aux))
