"""The random quantities of a family file: number ranges, whole-number ranges, choices, probabilities.

A range is ``[lo, hi]`` (lo <= hi) or a single number (lo = hi); a choice is a
string or a list of strings. Each is drawn from one ``numpy`` generator, and
each draw consumes the generator the same way whatever its value (a single
number still draws), so a family file whose ranges change keeps the other
draws of a scenario where they were.

Readers take a :class:`~planmpc._tables.TableReader` so every bad value is an
:class:`~planmpc.errors.InputError` naming the file and the dotted key.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._tables import _MISSING, TableReader, _describe, check_number


@dataclass(frozen=True)
class Range:
    """Uniform draw from ``[lo, hi]`` (a single value when lo == hi)."""

    lo: float
    hi: float

    def draw(self, rng: np.random.Generator) -> float:
        """One value in [lo, hi]."""
        return float(rng.uniform(self.lo, self.hi))

    def contains(self, x: float, tol: float = 1e-9) -> bool:
        """Whether ``x`` lies in the range (within ``tol``)."""
        return self.lo - tol <= x <= self.hi + tol

    def as_json(self) -> float | list[float]:
        """The value as a family file would write it."""
        return self.lo if self.lo == self.hi else [self.lo, self.hi]


@dataclass(frozen=True)
class IntRange:
    """Uniform draw of a whole number in ``[lo, hi]`` (both included)."""

    lo: int
    hi: int

    def draw(self, rng: np.random.Generator) -> int:
        """One whole number in [lo, hi]."""
        return int(rng.integers(self.lo, self.hi + 1))


@dataclass(frozen=True)
class Choice:
    """Uniform draw from a tuple of strings."""

    options: tuple[str, ...]

    def draw(self, rng: np.random.Generator) -> str:
        """One of the options."""
        return self.options[int(rng.integers(len(self.options)))]


def draw_event(rng: np.random.Generator, probability: float) -> bool:
    """True with ``probability`` (one uniform draw, always consumed)."""
    return bool(rng.random() < probability)


def read_range(
    t: TableReader,
    name: str,
    default: Any = _MISSING,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    exclusive_minimum: float | None = None,
    exclusive_maximum: float | None = None,
) -> Range:
    """A number or ``[lo, hi]`` with lo <= hi, every value within the bounds given.

    ``default`` is a number, a pair or a :class:`Range`; absent and without a
    default the key is required.
    """
    value = t.raw(name, default)
    if isinstance(value, Range):
        return value
    bounds: dict[str, Any] = dict(
        minimum=minimum, maximum=maximum, exclusive_minimum=exclusive_minimum, exclusive_maximum=exclusive_maximum
    )
    if isinstance(value, (list, tuple)):
        if len(value) != 2:
            raise t.error(name, f"expected a number or [lo, hi], got {_describe(list(value))}")
        lo, hi = (
            check_number(v, lambda msg, i=i: t.error(name, f"item {i}: {msg}"), **bounds)
            for i, v in enumerate(value)
        )
        if lo > hi:
            raise t.error(name, f"expected [lo, hi] with lo <= hi, got [{lo:g}, {hi:g}]")
        return Range(lo, hi)
    x = check_number(value, lambda msg: t.error(name, f"{msg} (or [lo, hi])"), **bounds)
    return Range(x, x)


def read_int_range(t: TableReader, name: str, default: Any = _MISSING, *, minimum: int = 0) -> IntRange:
    """A whole number or ``[lo, hi]`` of whole numbers >= ``minimum`` with lo <= hi."""
    value = t.raw(name, default)
    if isinstance(value, IntRange):
        return value
    items = list(value) if isinstance(value, (list, tuple)) else [value]
    if isinstance(value, (list, tuple)) and len(items) != 2:
        raise t.error(name, f"expected a whole number or [lo, hi], got {_describe(items)}")
    whole: list[int] = []
    for v in items:
        if isinstance(v, bool) or not isinstance(v, int):
            raise t.error(name, f"expected a whole number or [lo, hi] of whole numbers, got {_describe(value)}")
        if v < minimum:
            raise t.error(name, f"expected whole numbers >= {minimum}, got {_describe(value)}")
        whole.append(int(v))
    lo, hi = whole[0], whole[-1]
    if lo > hi:
        raise t.error(name, f"expected [lo, hi] with lo <= hi, got [{lo}, {hi}]")
    return IntRange(lo, hi)


def read_choice(t: TableReader, name: str, options: Sequence[str], default: Any = _MISSING) -> Choice:
    """A string or a non-empty list of strings, each one of ``options`` (did-you-mean on a typo)."""
    value = t.raw(name, default)
    if isinstance(value, Choice):
        return value
    items = value if isinstance(value, list) else [value]
    if not items:
        raise t.error(name, f"expected a string or a list of strings from {', '.join(map(repr, options))}, got []")
    for item in items:
        if not isinstance(item, str):
            raise t.error(name, f"expected a string or a list of strings, got {_describe(value)}")
        if item not in options:
            hint = difflib.get_close_matches(item, list(options), n=1)
            extra = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise t.error(name, f"expected one of {', '.join(map(repr, options))}, got {item!r}{extra}")
    return Choice(tuple(items))


def read_probability(t: TableReader, name: str, default: float) -> float:
    """A probability in [0, 1]."""
    return t.number(name, default, minimum=0.0, maximum=1.0)
