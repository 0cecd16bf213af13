"""Comparisons said in words, the same way in every report: which is better, by how much, or that they tie."""

from __future__ import annotations

#: Errors (m) closer than this are reported as alike.
ALIKE = 0.01


def compare_errors(a: str, error_a: float, b: str, error_b: float, what: str = "worst error") -> str:
    """A sentence comparing controller ``a``'s error (m) with ``b``'s: smaller, larger (worse), or alike.

    The ratio is always the larger error over the smaller one, so "2.0 times larger" and "2.0 times
    smaller" mean the same factor; within :data:`ALIKE` the two are called alike.
    """
    numbers = f"{error_a:.3f} m against {error_b:.3f} m"
    if abs(error_a - error_b) <= ALIKE:
        return f"{a} and {b} have about the same {what} ({numbers})"
    if error_a < error_b:
        return f"{a}'s {what} is {error_b / max(error_a, 1e-9):.1f} times smaller than {b}'s ({numbers})"
    return f"{a}'s {what} is {error_a / max(error_b, 1e-9):.1f} times larger than {b}'s ({numbers}): {a} is worse here"


def share_worse(a: str, b: str, worse: float, better: float, cases: int, margin_cm: float) -> str:
    """A sentence on how often ``a`` is worse and better than ``b`` by more than ``margin_cm`` (shares 0..1)."""
    verdict = f"{a} is worse than {b}" if worse > 0 else f"{a} is never worse than {b}"
    if worse > 0:
        verdict += f" by more than {margin_cm:g} cm on {worse:.1%} of the {cases} cases"
    else:
        verdict += f" by more than {margin_cm:g} cm on these {cases} cases"
    return f"{verdict}, and better on {better:.1%}."
