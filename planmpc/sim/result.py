"""The outcome of one closed-loop run: status, metrics, and the time series.

``SimResult.as_dict()`` is the ``simulate --json`` object of
docs/cli.md; ``SimLog.to_csv`` writes ``simulate --csv``. Neither
contains wall-clock times, so a seed determines both exactly.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path as FilePath
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..control.base import MpcStats

if TYPE_CHECKING:
    from .patch_estimates import PatchEstimate

FloatArray = NDArray[np.float64]

#: CSV columns required by the spec, in order (then every other logged column).
CSV_REQUIRED = ("t", "x", "y", "heading", "u", "v", "r", "omega_r", "omega_l", "s_ref", "error", "mu", "slip_r", "slip_l")


class SimStatus(str, Enum):
    """How a run ended."""

    COMPLETED = "completed"  # at rest within the goal tolerance after the reference ended
    STOPPED_SHORT = "stopped_short"  # at rest after the reference ended (or, ending at speed, at the end of the path), away from the goal
    LOST = "lost"  # farther than lost_distance from the path
    TIMEOUT = "timeout"  # not at rest by the time limit
    DIVERGED = "diverged"  # the plant left the model's range (non-finite state)


@dataclass(frozen=True)
class SimLog:
    """Time series, one row per control period; ``columns`` names the columns of ``data``.

    Attributes
    ----------
    columns : column names (see docs/problem-format.md and README for units)
    data : shape (K, len(columns))
    """

    columns: tuple[str, ...]
    data: FloatArray

    def __post_init__(self) -> None:
        self.data.setflags(write=False)

    def __getitem__(self, name: str) -> FloatArray:
        """One column, shape (K,)."""
        return self.data[:, self.columns.index(name)]

    def __len__(self) -> int:
        return self.data.shape[0]

    def to_csv(self, file: str | FilePath) -> FilePath:
        """Write the log: the spec's columns first, then the others; 9 significant digits.

        Units are in docs/cli.md. Written under a temporary name and renamed
        when complete: an interrupted write leaves the old file or none.
        """
        from ..files import atomic_open

        file = FilePath(file)
        order = [*CSV_REQUIRED, *(c for c in self.columns if c not in CSV_REQUIRED)]
        idx = [self.columns.index(c) for c in order]
        with atomic_open(file, "w", newline="", encoding="utf-8") as fh:
            writer = csv.writer(fh)
            writer.writerow(order)
            for row in self.data[:, idx]:
                writer.writerow([f"{v:.9g}" for v in row])
        return file


@dataclass(frozen=True)
class SimResult:
    """One closed-loop run.

    Attributes
    ----------
    problem, controller, seed : what ran
    status : how it ended; ``completed`` is ``status is COMPLETED``
    message : one line on how it ended
    time : simulated time at the end of the run (s)
    plan_time : duration (s) of the reference the run started from (the controller's first plan); the time
        limit is this plus ``[sim] time_margin``, and ``time / plan_time - 1`` is how much longer than its
        plan the run took (None when not known)
    error_max, error_rms : distance (m) from the reference point to the nominal path
        (projection in a moving window), largest and root-mean-square over the run
    error_final : distance (m) from the reference point to the goal at the end
    slip_time : time (s) with a driven wheel slipping (friction use >= 0.95,
        until it falls below 0.9)
    slip_events : number of times slipping began
    mpc : NMPC solver statistics (zeros without an NMPC)
    mu_estimate : the controller's last friction estimate, None if it has none
    wheel_error_rms : root-mean-square over the run and both wheels of the wheel speed against the speed
        the controller commanded (rad/s): how well the wheel loops track; None without commands logged
    mu_patches : how the estimate did on each of the floor's patches (:mod:`.patch_estimates`), empty for
        controllers without an estimate
    control_period, substeps : the loop's period (s) and RK4 substeps per period
    log : the time series
    wall_time : seconds of computation (not in :meth:`as_dict`: it varies run to run)
    """

    problem: str
    controller: str
    seed: int
    status: SimStatus
    message: str
    time: float
    error_max: float
    error_rms: float
    error_final: float
    slip_time: float
    slip_events: int
    control_period: float
    substeps: int
    log: SimLog = field(repr=False)
    mpc: MpcStats = field(default_factory=MpcStats)
    mu_estimate: float | None = None
    mu_patches: tuple[PatchEstimate, ...] = ()
    wheel_error_rms: float | None = None
    plan_time: float | None = None
    wall_time: float = field(default=0.0, compare=False)

    @property
    def completed(self) -> bool:
        """Reached the end of the path: at rest within the goal tolerance, never lost."""
        return self.status is SimStatus.COMPLETED

    @property
    def real_time_factor(self) -> float:
        """Simulated time per second of computation (inf when too fast to time)."""
        return self.time / self.wall_time if self.wall_time > 0 else float("inf")

    def as_dict(self) -> dict[str, Any]:
        """The ``simulate --json`` object (spec keys, then ``status``, ``message``, ``seed``, ``plant``)."""
        m = self.mpc
        return {
            "problem": self.problem,
            "controller": self.controller,
            "completed": self.completed,
            "time": self.time,
            "plan_time": self.plan_time,
            "error": {"max": self.error_max, "rms": self.error_rms, "final": self.error_final},
            "slip": {"time": self.slip_time, "events": self.slip_events},
            "wheel_error_rms": self.wheel_error_rms,
            "mpc": {
                "solves": m.solves,
                "median_ms": m.median_ms,
                "p95_ms": m.p95_ms,
                "max_ms": m.max_ms,
                "failures": m.failures,
                "fallbacks": m.fallbacks,
            },
            "mu_estimate": self.mu_estimate,
            "mu_patches": [p.as_dict() for p in self.mu_patches],
            "status": self.status.value,
            "message": self.message,
            "seed": self.seed,
            "plant": {"control_period": self.control_period, "substeps": self.substeps, "step": self.control_period / self.substeps},
        }
