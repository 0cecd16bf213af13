"""The units of work of a sweep, run by the workers: one closed-loop run, or one scenario's bound.

Each task takes a frozen spec that carries the scenario as problem-file data
(the TOML content as a dict), so a worker needs nothing but planmpc: no family
file, no shared file system. Tasks are pure functions of their spec (sensor
noise is seeded, the solvers start from the spec's data, never from a previous
task's solution), which is what makes a sweep's results the same on a process
pool, a local Dask cluster or a remote one.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

#: Track samples kept per run for the figures: one every this many control periods.
TRACK_DECIMATION = 5


@dataclass(frozen=True)
class ScenarioRef:
    """What a worker needs to rebuild a scenario's problem.

    Attributes
    ----------
    name : the scenario's name (a generated scenario's ``<family>-<index>``, or a problem's name)
    family : the family it belongs to ("problems" for problem files)
    index : its index in the family (None for problem files)
    fingerprint : hash of ``data``
    data : the problem file's content
    """

    name: str
    family: str
    index: int | None
    fingerprint: str
    data: dict[str, Any]

    def problem(self) -> Any:
        """The validated :class:`~planmpc.problem.Problem`."""
        from ..loader import parse_problem

        return parse_problem(self.data, Path(f"{self.name}.toml"))


@dataclass(frozen=True)
class RunSpec:
    """One closed-loop run: a scenario, a controller and a sensor-noise seed."""

    scenario: ScenarioRef
    controller: str
    seed: int
    nmpc_mode: str = "rti"

    @property
    def key(self) -> tuple[str, str, str, int]:
        """(scenario name, fingerprint, controller, seed): what identifies the run in the store."""
        return (self.scenario.name, self.scenario.fingerprint, self.controller, self.seed)


@dataclass(frozen=True)
class RunOutcome:
    """A finished run.

    Attributes
    ----------
    spec : what ran
    result : the ``simulate --json`` object, None when the run raised
    error : the exception's one-line description, None when it did not
    wall_s : the task's wall time (s), set-up included
    track : decimated (x, y) of the reference point (m), shape (K, 2), float32; None on error
    """

    spec: RunSpec
    result: dict[str, Any] | None
    error: str | None
    wall_s: float
    track: np.ndarray | None


@dataclass(frozen=True)
class BoundOutcome:
    """A scenario's clairvoyant bounds.

    Attributes
    ----------
    scenario : the scenario's name and fingerprint
    bound : the robot bound (m), None when there is no patch or the solve failed
    pointmass : the point-mass bound (m), None likewise
    status, message : the robot bound's status and message
    wall_s : the task's wall time (s)
    """

    scenario: tuple[str, str]
    bound: float | None
    pointmass: float | None
    status: str
    message: str
    wall_s: float


def run_one(spec: RunSpec) -> RunOutcome:
    """Simulate one run. Exceptions are caught and returned: a run that raises is a finding, not a crash."""
    from ..sim.simulator import simulate

    t0 = time.perf_counter()
    try:
        problem = spec.scenario.problem()
        sim = simulate(problem, spec.controller, seed=spec.seed, controller_options={"nmpc_mode": spec.nmpc_mode})
    except Exception as exc:  # noqa: BLE001 - recorded in the results as this run's error
        return RunOutcome(spec, None, f"{type(exc).__name__}: {exc}".replace("\n", " "), time.perf_counter() - t0, None)
    xy = np.column_stack([sim.log["x"], sim.log["y"]])[::TRACK_DECIMATION].astype(np.float32)
    return RunOutcome(spec, sim.as_dict(), None, time.perf_counter() - t0, xy)


def bound_one(scenario: ScenarioRef) -> BoundOutcome:
    """The clairvoyant robot bound and the point-mass bound of one scenario."""
    t0 = time.perf_counter()
    key = (scenario.name, scenario.fingerprint)
    try:
        from ..clairvoyant import clairvoyant_bound, pointmass_bound

        problem = scenario.problem()
        robot = clairvoyant_bound(problem)
        point = pointmass_bound(problem)
    except Exception as exc:  # noqa: BLE001 - a bound that raises is recorded as failed
        return BoundOutcome(key, None, None, "failed", f"{type(exc).__name__}: {exc}".replace("\n", " "), time.perf_counter() - t0)
    value = robot.value if robot.value is not None and math.isfinite(robot.value) else None
    pm = point.value if point.value is not None and math.isfinite(point.value) else None
    status = getattr(robot.status, "value", str(robot.status))
    return BoundOutcome(key, value, pm, status, robot.message, time.perf_counter() - t0)
