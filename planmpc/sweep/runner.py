"""Run a sweep: every scenario x controller x seed, resumably, on an engine, then summarise.

Order of work: each scenario with a friction patch first gets its bound
(:func:`~.tasks.bound_one`), then its runs (:func:`~.tasks.run_one`), so
that every results line carries its scenario's bound; scenarios without a
patch (bound null) and scenarios whose bound is cached start with their runs.
The queue holds everything at once, so no worker waits.

Resumption: runs already in ``DIR/results.jsonl`` (same scenario
fingerprint, controller, seed) are skipped and bounds in ``DIR/bounds.jsonl``
are reused. A worker that dies (or a node that is lost) only costs the tasks
it was running: they are submitted again, at most :data:`MAX_TRIES` times.
An interrupted sweep stops at once; every finished run is on disk.
"""

from __future__ import annotations

import math
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

from .engine import DaskEngine, Engine, ProcessEngine
from .sources import SweepScenario, SweepSource
from .store import SweepStore
from .tasks import BoundOutcome, RunOutcome, RunSpec, bound_one, run_one

#: Submissions of one task before the sweep gives up on it (it stays missing, for the next resume).
MAX_TRIES = 3


@dataclass(frozen=True)
class SweepRequest:
    """What to run.

    Attributes
    ----------
    sources : the groups of scenarios
    controllers : controller names (``planmpc simulate --controller``)
    seeds : sensor-noise seeds [A, B)
    nmpc_mode : how the NMPC controllers solve (rti, converged, opti)
    """

    sources: tuple[SweepSource, ...]
    controllers: tuple[str, ...]
    seeds: tuple[int, int] = (0, 1)
    nmpc_mode: str = "rti"

    def runs(self) -> list[RunSpec]:
        """Every run, in order: scenario, then seed, then controller."""
        return [
            RunSpec(sc.ref, c, seed, self.nmpc_mode)
            for src in self.sources
            for sc in src.scenarios
            for seed in range(*self.seeds)
            for c in self.controllers
        ]

    def scenarios(self) -> list[SweepScenario]:
        """Every scenario, in order."""
        return [sc for src in self.sources for sc in src.scenarios]


@dataclass(frozen=True)
class SweepOutcome:
    """What a sweep did.

    Attributes
    ----------
    directory : the output directory
    requested, skipped, ran, missing : runs asked for, found already done, run now, left undone (workers lost)
    errors : runs (of all requested) whose simulation raised
    bounds_solved : bounds computed now
    workers : the engine's worker count
    engine : a description of the engine
    wall_s : wall time of the execution phase (s): from the engine's start to the last result
    task_s : summed wall time of the tasks that finished now (s)
    records : the results lines of every requested run that is done
    """

    directory: Path
    requested: int
    skipped: int
    ran: int
    missing: int
    errors: int
    bounds_solved: int
    workers: int
    engine: str
    wall_s: float
    task_s: float
    records: tuple[dict[str, Any], ...] = field(repr=False, default=())

    @property
    def efficiency(self) -> float | None:
        """Parallel efficiency: summed task time over (workers x wall time); None when nothing ran."""
        if self.wall_s <= 0 or self.task_s <= 0:
            return None
        return self.task_s / (self.workers * self.wall_s)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready (without the records)."""
        return {
            "directory": str(self.directory),
            "requested": self.requested,
            "skipped": self.skipped,
            "ran": self.ran,
            "missing": self.missing,
            "errors": self.errors,
            "bounds_solved": self.bounds_solved,
            "workers": self.workers,
            "engine": self.engine,
            "wall_s": self.wall_s,
            "task_s": self.task_s,
            "efficiency": self.efficiency,
        }


def _version() -> str:
    from .. import __version__

    return __version__


def run_record(outcome: RunOutcome, scenario: SweepScenario, bound: dict[str, Any]) -> dict[str, Any]:
    """The results line of a finished run (keys in docs/cli.md)."""
    spec, result = outcome.spec, outcome.result
    b = bound.get("bound")
    excess = result["error"]["max"] - b if result is not None and b is not None else None
    return {
        "problem": spec.scenario.name,
        "family": spec.scenario.family,
        "index": spec.scenario.index,
        "fingerprint": spec.scenario.fingerprint,
        "controller": spec.controller,
        "seed": spec.seed,
        "nmpc_mode": spec.nmpc_mode,
        "bound": b,
        "bound_pointmass": bound.get("pointmass"),
        "bound_status": bound.get("status"),
        "excess": excess,
        "result": result,
        "error": outcome.error,
        "wall_s": outcome.wall_s,
        "scenario": scenario.params,
        "planmpc": _version(),
    }


def bound_record(outcome: BoundOutcome) -> dict[str, Any]:
    """The ``bounds.jsonl`` line of a scenario."""
    name, fingerprint = outcome.scenario
    return {
        "problem": name,
        "fingerprint": fingerprint,
        "bound": outcome.bound,
        "pointmass": outcome.pointmass,
        "status": outcome.status,
        "message": outcome.message,
        "wall_s": outcome.wall_s,
    }


NO_PATCH = {"bound": None, "pointmass": None, "status": "no_patch"}


class _Progress:
    """A progress bar with ETA on stderr (tqdm), or nothing."""

    def __init__(self, total: int, enabled: bool, what: str) -> None:
        self.bar = None
        if enabled and total:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=what, unit="task", file=sys.stderr, dynamic_ncols=True, smoothing=0.05)

    def step(self, postfix: str) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(postfix, refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _say(message: str, enabled: bool) -> None:
    if enabled:
        print(f"[sweep] {message}", file=sys.stderr, flush=True)


def make_engine(workers: int | None = None, scheduler: str | None = None) -> Engine:
    """The default engine (this machine's cores), or a Dask client on ``scheduler``."""
    if scheduler:
        return DaskEngine(scheduler)
    return ProcessEngine(workers)


def run_sweep(
    request: SweepRequest,
    out: str | Path,
    *,
    engine: Engine | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
) -> SweepOutcome:
    """Run what is missing of ``request`` into ``out`` and return the outcome (the summary is the caller's).

    Parameters
    ----------
    request
        Scenarios, controllers, seeds.
    out
        The output directory (created; see :mod:`.store`).
    engine
        Where to run (default: :func:`make_engine` of ``workers`` and ``scheduler``);
        an engine given here is not closed.
    progress
        Show progress on stderr.
    """
    runs = request.runs()
    scenarios = {sc.name: sc for sc in request.scenarios()}
    with SweepStore(out) as store:
        todo = [spec for spec in runs if not store.has_run(spec.key)]
        skipped = len(runs) - len(todo)
        by_scenario: dict[str, list[RunSpec]] = {}
        for spec in todo:
            by_scenario.setdefault(spec.scenario.name, []).append(spec)
        need_bound = [
            scenarios[name]
            for name in by_scenario
            if scenarios[name].has_patch and store.bound((name, scenarios[name].ref.fingerprint)) is None
        ]
        if skipped:
            _say(f"{skipped} of {len(runs)} runs are already in {store.directory}; running the other {len(todo)}", progress)
        if not todo:
            return _outcome(store, request, runs, skipped, 0, 0, 0, 0.0, 0.0, 1, "none")
        if engine is None:
            from .warmup import compile_models

            compile_models([scenarios[name].ref for name in by_scenario], request.controllers)
        own = engine is None
        t_start = time.perf_counter()
        engine = engine or make_engine(workers, scheduler)
        _say(f"{len(todo)} runs and {len(need_bound)} bounds on {engine.description}", progress)
        bar = _Progress(len(todo) + len(need_bound), progress, "sweep")
        pending: dict[Any, tuple[str, Any, int]] = {}
        generation = [0]
        tries: Counter[Any] = Counter()
        ran = bounds = missing = 0
        task_s = 0.0

        def task_id(kind: str, item: Any) -> tuple[str, Any]:
            return (kind, item.name if kind == "bound" else item.key)

        def submit(kind: str, item: Any) -> None:
            tries[task_id(kind, item)] += 1
            if kind == "bound":
                future = engine.submit(bound_one, item.ref, key=f"bound-{item.name}-{item.ref.fingerprint[:8]}")
            else:
                future = engine.submit(run_one, item, key=f"run-{item.scenario.name}-{item.controller}-s{item.seed}")
            pending[future] = (kind, item, generation[0])

        def submit_runs(name: str) -> None:
            for spec in by_scenario[name]:
                submit("run", spec)

        try:
            for sc in need_bound:
                submit("bound", sc)
            for name in by_scenario:
                if not scenarios[name].has_patch or store.bound((name, scenarios[name].ref.fingerprint)) is not None:
                    submit_runs(name)
            while pending:
                done, _ = engine.wait(list(pending))
                lost: list[tuple[str, Any]] = []
                restart = False
                for future in done:
                    kind, item, gen = pending.pop(future)
                    exc = _exception(future)
                    if exc is not None and engine.is_lost(exc):
                        lost.append((kind, item))
                        restart = restart or gen == generation[0]
                        continue
                    if exc is not None:  # the task functions catch everything: this is a bug in planmpc
                        raise exc
                    if kind == "bound":
                        outcome: BoundOutcome = future.result()
                        store.add_bound(bound_record(outcome))
                        bounds += 1
                        task_s += outcome.wall_s
                        bar.step(f"bound {outcome.scenario[0]}")
                        submit_runs(outcome.scenario[0])
                    else:
                        run: RunOutcome = future.result()
                        sc = scenarios[run.spec.scenario.name]
                        bound = store.bound((sc.name, sc.ref.fingerprint)) if sc.has_patch else NO_PATCH
                        store.add_run(run_record(run, sc, bound or NO_PATCH), run.track)
                        ran += 1
                        task_s += run.wall_s
                        bar.step(f"{run.spec.scenario.name} {run.spec.controller}")
                if restart:
                    engine.restart()
                    generation[0] += 1
                for kind, item in lost:
                    if tries[task_id(kind, item)] < MAX_TRIES:
                        submit(kind, item)
                    else:
                        missing += 1 if kind == "run" else len(by_scenario[item.name])
                        bar.step("gave up on a task whose workers kept dying")
        finally:
            bar.close()
            if own:
                engine.close()
        wall = time.perf_counter() - t_start
        return _outcome(store, request, runs, skipped, ran, missing, bounds, wall, task_s, engine.workers, engine.description)


def _exception(future: Any) -> BaseException | None:
    import concurrent.futures as cf

    try:
        return future.exception()
    except cf.CancelledError as exc:
        return exc
    except Exception as exc:  # noqa: BLE001 - a Dask future whose worker vanished reports it here
        return exc


def _outcome(
    store: SweepStore,
    request: SweepRequest,
    runs: Sequence[RunSpec],
    skipped: int,
    ran: int,
    missing: int,
    bounds: int,
    wall: float,
    task_s: float,
    workers: int,
    engine: str,
) -> SweepOutcome:
    records = tuple(r for r in (store.run(spec.key) for spec in runs) if r is not None)
    errors = sum(1 for r in records if r.get("error"))
    return SweepOutcome(
        store.directory, len(runs), skipped, ran, missing, errors, bounds, workers, engine, wall, task_s, records
    )


def efficiency_line(outcome: SweepOutcome) -> str:
    """One line on what ran and how well the cores were used."""
    eff = outcome.efficiency
    eff_text = "" if eff is None or not math.isfinite(eff) else f", parallel efficiency {eff:.0%}"
    return (
        f"{outcome.ran} runs and {outcome.bounds_solved} bounds in {outcome.wall_s:.1f} s on {outcome.engine} "
        f"(summed task time {outcome.task_s:.1f} s{eff_text}); {outcome.skipped} already done, "
        f"{outcome.missing} missing, {outcome.errors} raised"
    )
