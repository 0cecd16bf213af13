"""Run a sweep: every scenario x controller x seed, resumably, on an engine, then summarise.

Order of work: controller by controller (all scenarios of the first, then of
the next), so that when a controller that reaches a patch in the same state as
an earlier one runs, the earlier run's bound is known and handed to it
(:attr:`~.tasks.RunSpec.known_bounds`). Tasks are submitted a few per worker
at a time (:data:`IN_FLIGHT_PER_WORKER`), each with the bounds known when it
is submitted, so no worker waits and little is solved twice.

Resumption: runs already in ``DIR/results.jsonl`` (same scenario
fingerprint, controller, seed) are skipped; solved bounds are kept in
``DIR/bounds.jsonl`` and reused. A worker that dies (or a node that is lost)
only costs the tasks it was running: they are submitted again, at most
:data:`MAX_TRIES` times. An interrupted sweep stops at once; every finished
run is on disk.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .engine import DaskEngine, Engine, ProcessEngine
from .sources import SweepScenario, SweepSource
from .store import SweepStore
from .tasks import EntryKey, RunOutcome, RunSpec, run_one

#: Submissions of one task before the sweep gives up on it (it stays missing, for the next resume).
MAX_TRIES = 3
#: Tasks kept submitted per worker (the rest wait in the runner, to be handed the bounds known by then).
IN_FLIGHT_PER_WORKER = 2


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
        """Every run, in order: controller, then scenario, then seed."""
        return [
            RunSpec(sc.ref, c, seed, self.nmpc_mode)
            for c in self.controllers
            for src in self.sources
            for sc in src.scenarios
            for seed in range(*self.seeds)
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
    bounds_solved : bounds solved now (the others were known)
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


def run_record(outcome: RunOutcome, scenario: SweepScenario) -> dict[str, Any]:
    """The results line of a finished run (keys in docs/cli.md)."""
    spec, result = outcome.spec, outcome.result
    bound = outcome.bound or NO_PATCH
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
        "bound_model": bound.get("model"),
        "bound_entry": bound.get("entry"),
        "excess": excess,
        "result": result,
        "error": outcome.error,
        "wall_s": outcome.wall_s,
        "bound_s": outcome.bound_s,
        "scenario": scenario.params,
        "planmpc": _version(),
    }


def bound_line(scenario: SweepScenario, key: EntryKey, bound: dict[str, Any]) -> dict[str, Any]:
    """The ``bounds.jsonl`` line of a solved bound."""
    return {"problem": scenario.name, "fingerprint": scenario.ref.fingerprint, "entry_key": list(key), **bound}


NO_PATCH: dict[str, Any] = {"bound": None, "pointmass": None, "status": "no_patch"}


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
    bounds: bool = True,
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
    bounds
        Solve each run's clairvoyant bound (the most expensive part after the runs themselves).
    """
    runs = [dataclasses.replace(spec, bounds=bounds) for spec in request.runs()]
    scenarios = {sc.name: sc for sc in request.scenarios()}
    with SweepStore(out) as store:
        todo = [spec for spec in runs if not store.has_run(spec.key)]
        skipped = len(runs) - len(todo)
        if skipped:
            _say(f"{skipped} of {len(runs)} runs are already in {store.directory}; running the other {len(todo)}", progress)
        if not todo:
            return _outcome(store, request, runs, skipped, 0, 0, 0, 0.0, 0.0, 1, "none")
        known: dict[str, dict[EntryKey, dict[str, Any]]] = {}
        for line in store.bounds.records:
            known.setdefault(line["fingerprint"], {})[tuple(line["entry_key"])] = {
                k: v for k, v in line.items() if k not in ("problem", "fingerprint", "entry_key")
            }
        own = engine is None
        if own:
            from .warmup import compile_models

            compile_models(list({spec.scenario.name: spec.scenario for spec in todo}.values()), request.controllers)
        t_start = time.perf_counter()
        engine = engine or make_engine(workers, scheduler)
        _say(f"{len(todo)} runs on {engine.description}", progress)
        bar = _Progress(len(todo), progress, "sweep")
        queue = list(reversed(todo))  # popped from the end: in order
        in_flight = max(1, IN_FLIGHT_PER_WORKER * engine.workers)
        pending: dict[Any, tuple[RunSpec, int]] = {}
        generation = [0]
        tries: Counter[Any] = Counter()
        ran = solved = missing = 0
        task_s = 0.0

        def submit(spec: RunSpec) -> None:
            fp = spec.scenario.fingerprint
            spec = dataclasses.replace(spec, known_bounds=tuple(known.get(fp, {}).items()))
            tries[spec.key] += 1
            key = f"run-{spec.scenario.name}-{spec.controller}-s{spec.seed}-{tries[spec.key]}"
            try:
                future = engine.submit(run_one, spec, key=key)
            except Exception as exc:  # noqa: BLE001 - a pool broken by a dead worker refuses new work
                if not engine.is_lost(exc):
                    raise
                engine.restart()
                generation[0] += 1
                future = engine.submit(run_one, spec, key=key)
            pending[future] = (spec, generation[0])

        try:
            while queue or pending:
                while queue and len(pending) < in_flight:
                    submit(queue.pop())
                done, _ = engine.wait(list(pending))
                lost: list[RunSpec] = []
                restart = False
                for future in done:
                    spec, gen = pending.pop(future)
                    exc = _exception(future)
                    if exc is not None and engine.is_lost(exc):
                        lost.append(spec)
                        restart = restart or gen == generation[0]
                        continue
                    if exc is not None:  # the task function catches everything: this is a bug in planmpc
                        raise exc
                    run: RunOutcome = future.result()
                    sc = scenarios[run.spec.scenario.name]
                    if run.entry_key is not None and run.bound is not None and run.bound_s > 0:
                        table = known.setdefault(sc.ref.fingerprint, {})
                        if run.entry_key not in table:
                            table[run.entry_key] = run.bound
                            store.add_bound(bound_line(sc, run.entry_key, run.bound))
                            solved += 1
                    store.add_run(run_record(run, sc), run.track)
                    ran += 1
                    task_s += run.wall_s
                    bar.step(f"{run.spec.scenario.name} {run.spec.controller}")
                if restart:
                    engine.restart()
                    generation[0] += 1
                for spec in lost:
                    if tries[spec.key] < MAX_TRIES:
                        queue.append(spec)
                    else:
                        missing += 1
                        bar.step("gave up on a run whose workers kept dying")
        finally:
            bar.close()
            if own:
                engine.close()
        wall = time.perf_counter() - t_start
        return _outcome(store, request, runs, skipped, ran, missing, solved, wall, task_s, engine.workers, engine.description)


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
