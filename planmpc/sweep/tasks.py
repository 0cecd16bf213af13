"""The unit of work of a sweep, run by the workers: one closed-loop run and its clairvoyant bound.

A task takes a frozen spec that carries the scenario as problem-file data
(the TOML content as a dict), so a worker needs nothing but planmpc: no family
file, no shared file system. Tasks are pure functions of their spec (sensor
noise is seeded, the solvers start from the spec's data, never from a previous
task's solution), which is what makes a sweep's results the same on a process
pool, a local Dask cluster or a remote one.

The bound of a run
------------------
The clairvoyant bound (:mod:`planmpc.clairvoyant`, see :func:`bound_record`
for the model) is computed from the run's *own* state where its wheels first
touch a patch
(:func:`~planmpc.clairvoyant.entry.entry_from_run`): the least largest
distance from the path that any controller arriving there in that state, and
learning the whole floor at that instant, could keep. Started from the
nominal plan's state instead, it is beaten by real runs (the NMPC meets a
patch behind a sharp junction slower than a plan that steps its yaw rate
there), which would make it no bound. Controllers that behave alike until the
patch (``nmpc``, ``combined`` and ``perfect-detection`` learn nothing before
it) reach it in the same state, so the runner hands each task the bounds
already known for its scenario (:attr:`RunSpec.known_bounds`), keyed by the
entry state rounded to :data:`ENTRY_DECIMALS`, and a bound is solved once.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: Track samples kept per run for the figures: one every this many control periods.
TRACK_DECIMATION = 5
#: Entry states equal to this many decimals (SI units) share a bound.
ENTRY_DECIMALS = 4
#: ipopt's iteration cap of the first try at a bound: most converge in 20-130 iterations (monotone barrier),
#: and the few that do not are solved faster by the second try than by more of the first (measured on
#: ice-on-curves 30 and 56: 500 monotone iterations, 40-65 s, without converging).
FIRST_MAX_ITER = 150
#: ipopt's settings for the second try at a bound whose first solve failed.
RETRY_OPTIONS: dict[str, Any] = {"max_iter": 500, "tol": 1e-6, "mu_strategy": "adaptive"}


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


#: An entry state, rounded: (speed, yaw rate, offset, heading error, lateral velocity).
EntryKey = tuple[float, float, float, float, float]


@dataclass(frozen=True)
class RunSpec:
    """One closed-loop run: a scenario, a controller and a sensor-noise seed.

    Attributes
    ----------
    scenario, controller, seed, nmpc_mode : what runs
    bounds : compute the run's clairvoyant bound (when the scenario has a patch and the run reaches it)
    known_bounds : bounds already solved for this scenario, by entry state
    """

    scenario: ScenarioRef
    controller: str
    seed: int
    nmpc_mode: str = "rti"
    bounds: bool = True
    known_bounds: tuple[tuple[EntryKey, dict[str, Any]], ...] = field(default=(), compare=False)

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
    wall_s : the task's wall time (s), the bound's included
    track : decimated (x, y) of the reference point (m), shape (K, 2), float32; None on error
    bound : the run's bound (see :func:`bound_record`); None when there is none to compute
    entry_key : the rounded entry state the bound belongs to
    bound_s : wall time spent on the bound in this task (s; 0 when it was known)
    """

    spec: RunSpec
    result: dict[str, Any] | None
    error: str | None
    wall_s: float
    track: np.ndarray | None
    bound: dict[str, Any] | None = None
    entry_key: EntryKey | None = None
    bound_s: float = 0.0


def entry_key(entry: Any) -> EntryKey:
    """The rounded entry state (speed, yaw rate, offset, heading error, lateral velocity)."""
    values = (entry.speed, entry.yaw_rate, entry.offset, entry.heading_error, entry.lateral_velocity)
    return tuple(round(float(v), ENTRY_DECIMALS) for v in values)  # type: ignore[return-value]


def _finite(value: float | None) -> float | None:
    return value if value is not None and math.isfinite(value) else None


def bound_record(problem: Any, entry: Any) -> dict[str, Any]:
    """The run's bounds from ``entry``: the robot's and the point mass's, value (m), status, message, model.

    The robot bound is the free-sliding relaxation (``sideslip="free"``, physics only: no motion
    limits), the one robot model of :mod:`planmpc.clairvoyant` that is a relaxation of the plant,
    whose tyres slip: the planners' no-slip model (``"none"``) is tighter but real runs beat it by
    a few millimetres where they slide, so it is no bound. When ipopt fails (:data:`FIRST_MAX_ITER`
    iterations), the program is solved once more with :data:`RETRY_OPTIONS` (more iterations, a looser
    tolerance, the other barrier strategy). When that fails too, or the run is (nearly) at rest where
    it touches the patch (the programs, posed along s, need ``ds/dt >= v_min``: a patch where the
    path starts), the bound is
    the run's distance from the path at the patch, ``|entry.offset|``, which no controller can undo:
    valid, but weaker. ``model`` says which: ``"free"``, ``"free-retry"`` or ``"entry-offset"``
    (then ``status`` is ``"offset"`` and ``message`` says why).
    """
    from ..clairvoyant import BoundStatus, clairvoyant_bound, pointmass_bound
    from ..clairvoyant.window import BoundOptions

    state = dataclasses.asdict(entry)

    def offset_only(why: str) -> dict[str, Any]:
        return {
            "bound": abs(entry.offset), "pointmass": None, "status": "offset", "model": "entry-offset",
            "message": f"{why}: the bound is the run's offset at the patch", "entry": state,
        }

    options = BoundOptions(sideslip="free", max_iter=FIRST_MAX_ITER)
    if entry.speed < options.v_min:
        return offset_only(f"at {entry.speed:.3g} m/s where it touches the patch, below v_min {options.v_min} m/s")
    try:
        model = "free"
        robot = clairvoyant_bound(problem, entry=entry, options=options)
        if robot.status is BoundStatus.FAILED:
            model = "free-retry"
            robot = clairvoyant_bound(problem, entry=entry, options=dataclasses.replace(options, **RETRY_OPTIONS))
        if robot.status is BoundStatus.FAILED:
            return offset_only(f"ipopt failed twice ({robot.message})")
        point = pointmass_bound(problem, entry=entry)
    except Exception as exc:  # noqa: BLE001 - a bound that raises is recorded as failed
        return {"bound": None, "pointmass": None, "status": "failed", "message": f"{type(exc).__name__}: {exc}".replace("\n", " ")}
    return {
        "bound": _finite(robot.value),
        "pointmass": _finite(point.value),
        "status": getattr(robot.status, "value", str(robot.status)),
        "message": robot.message,
        "model": model,
        "entry": state,
    }


def run_one(spec: RunSpec) -> RunOutcome:
    """Simulate one run and bound it. Exceptions are caught and returned: a run that raises is a finding, not a crash."""
    from ..sim.simulator import simulate

    t0 = time.perf_counter()
    try:
        problem = spec.scenario.problem()
        sim = simulate(problem, spec.controller, seed=spec.seed, controller_options={"nmpc_mode": spec.nmpc_mode})
    except Exception as exc:  # noqa: BLE001 - recorded in the results as this run's error
        return RunOutcome(spec, None, f"{type(exc).__name__}: {exc}".replace("\n", " "), time.perf_counter() - t0, None)
    xy = np.column_stack([sim.log["x"], sim.log["y"]])[::TRACK_DECIMATION].astype(np.float32)
    bound, key, bound_s = None, None, 0.0
    if spec.bounds and problem.surface.patches:
        from ..clairvoyant.entry import entry_from_run

        entry = entry_from_run(problem, sim.log)
        if entry is None:
            bound = {"bound": None, "pointmass": None, "status": "not_reached", "message": "the run never reached a patch"}
        else:
            key = entry_key(entry)
            bound = dict(spec.known_bounds).get(key)
            if bound is None:
                t1 = time.perf_counter()
                bound = bound_record(problem, entry)
                bound_s = time.perf_counter() - t1
    return RunOutcome(spec, sim.as_dict(), None, time.perf_counter() - t0, xy, bound, key, bound_s)
