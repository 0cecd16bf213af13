"""The signal that one draw of a scenario failed and must be re-drawn."""

from __future__ import annotations


class Redraw(Exception):
    """This draw gives no valid scenario; ``key`` (dotted, in the family file) is the reason's place.

    Raised inside the generator only; after a bounded number of re-draws the
    last one becomes an :class:`~planmpc.errors.InputError` naming the key.
    """

    def __init__(self, key: str, message: str) -> None:
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}")


def quantize(x: float, digits: int, lo: float, hi: float) -> float:
    """``x`` rounded to ``digits`` decimals, kept within [lo, hi] (drawn values read well in files)."""
    return float(min(max(round(x, digits), lo), hi))
