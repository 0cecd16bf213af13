"""What a clairvoyant bound returns: a status, the value, its window and the optimal motion along s."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: Largest number of samples of the solution arrays in :meth:`BoundResult.as_dict` (downsampled evenly).
DICT_SAMPLES = 200


class BoundStatus(str, Enum):
    """Outcome of a bound.

    ``no_patch``: the floor has no patch on the path, so there is nothing to
    bound (the value is None); ``solved``: the optimal control problem was
    solved; ``failed``: it was not (the message says why: ipopt's status, or a
    window the formulation cannot hold).
    """

    NO_PATCH = "no_patch"
    SOLVED = "solved"
    FAILED = "failed"


def _empty() -> FloatArray:
    return np.zeros(0)


@dataclass(frozen=True)
class BoundResult:
    """A lower bound on the largest distance from the path, or why there is none.

    Attributes
    ----------
    kind : ``"robot"`` or ``"pointmass"``: which model gave it
    status : see :class:`BoundStatus`
    value : the bound (m), None unless ``status`` is SOLVED
    s_start, s_end : the window along the path (m); NaN for ``no_patch``
    entry_speed : the nominal plan's speed at ``s_start`` (m/s); NaN for ``no_patch``
    solve_ms : wall time of the solve (ms), without the one-off build of the program
    build_ms : wall time of building the program when this call built it (ms), else 0
    iterations : ipopt iterations
    intervals : grid intervals N of the program
    message : why, when not SOLVED ("" otherwise)
    s : arc length of the solution's nodes (m), shape (N + 1,) (empty unless SOLVED)
    e : lateral offset from the path at the nodes (m, + left), shape (N + 1,)
    speed : the model's forward speed at the nodes (m/s), shape (N + 1,): the axle's body-frame
        forward speed u (robot) or the point's speed v (point mass)
    plan_speed : the nominal plan's speed at the nodes (m/s), shape (N + 1,)
    t : time of the nodes from the window's start (s), shape (N + 1,)
    info : model-specific details (e.g. the cornering capacity of the point mass)
    """

    kind: str
    status: BoundStatus
    value: float | None = None
    s_start: float = float("nan")
    s_end: float = float("nan")
    entry_speed: float = float("nan")
    solve_ms: float = 0.0
    build_ms: float = 0.0
    iterations: int = 0
    intervals: int = 0
    message: str = ""
    s: FloatArray = field(default_factory=_empty, repr=False)
    e: FloatArray = field(default_factory=_empty, repr=False)
    speed: FloatArray = field(default_factory=_empty, repr=False)
    plan_speed: FloatArray = field(default_factory=_empty, repr=False)
    t: FloatArray = field(default_factory=_empty, repr=False)
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def solved(self) -> bool:
        """Whether there is a value."""
        return self.status is BoundStatus.SOLVED

    def as_dict(self, arrays: bool = False) -> dict[str, Any]:
        """JSON-ready dict; NaN becomes None. ``arrays``: add t, s, e, speed, plan_speed, downsampled to at most
        :data:`DICT_SAMPLES` nodes (both ends kept)."""

        def num(x: float) -> float | None:
            return None if x is None or not np.isfinite(x) else float(x)

        out: dict[str, Any] = {
            "kind": self.kind,
            "status": self.status.value,
            "value": num(self.value) if self.value is not None else None,
            "s_start": num(self.s_start),
            "s_end": num(self.s_end),
            "entry_speed": num(self.entry_speed),
            "solve_ms": float(self.solve_ms),
            "build_ms": float(self.build_ms),
            "iterations": int(self.iterations),
            "intervals": int(self.intervals),
            "message": self.message,
            "info": {k: (num(v) if isinstance(v, float) else v) for k, v in self.info.items()},
        }
        if arrays and len(self.s):
            idx = np.unique(np.linspace(0, len(self.s) - 1, min(len(self.s), DICT_SAMPLES)).round().astype(int))
            for name in ("t", "s", "e", "speed", "plan_speed"):
                out[name] = [float(x) for x in getattr(self, name)[idx]]
        return out
