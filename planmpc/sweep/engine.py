"""Where a sweep's tasks run: this machine's cores (a process pool) or a Dask cluster.

Both engines offer the same three operations to the runner: ``submit`` a task,
``wait`` for some to finish, and ``restart`` after the workers were lost. The
runner keeps each future's spec, so a lost worker only means resubmitting what
was in flight; nothing finished is lost (it is on disk already).

- :class:`ProcessEngine` (the default): ``concurrent.futures`` processes,
  started fresh (``spawn``), one task at a time per process, one per core
  unless told otherwise. A killed worker breaks the pool; ``restart`` builds
  a new one.
- :class:`DaskEngine`: a ``distributed.Client``, for a scheduler address
  (``tcp://host:port``; start workers with ``--nthreads 1``: the tasks are
  Python-heavy and hold the GIL) or a client the caller made, e.g. on a
  ``LocalCluster``. The scheduler reschedules the tasks of a lost worker by
  itself (``retries`` more times).
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import sys
from collections.abc import Callable, Iterable
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Protocol

#: Environment of worker processes: one thread per library, since the engine already uses every core.
WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}

#: Exceptions of a future that mean "the worker was lost", not "the task failed".
LOST: tuple[type[BaseException], ...] = (BrokenProcessPool, cf.CancelledError)


class Engine(Protocol):
    """What the runner needs of an execution engine."""

    workers: int
    description: str

    def submit(self, fn: Callable[..., Any], arg: Any, key: str) -> Any:
        """Start ``fn(arg)``; returns a future (``result()``, ``exception()``)."""
        ...

    def wait(self, futures: Iterable[Any]) -> tuple[set[Any], set[Any]]:
        """Block until at least one of ``futures`` is done: (done, not done)."""
        ...

    def is_lost(self, exc: BaseException) -> bool:
        """Whether a future's exception means its worker was lost (resubmit it)."""
        ...

    def restart(self) -> None:
        """Make the engine usable again after lost workers."""
        ...

    def close(self) -> None:
        """Stop the workers this engine started."""
        ...


def _init_worker() -> None:
    from ..dynamics import compile as compile_cache
    from ..planning import passes_c

    compile_cache.on_compile = None  # the main process says it once
    passes_c.on_compile = None


class ProcessEngine:
    """A pool of fresh worker processes on this machine.

    Parameters
    ----------
    workers
        Processes (default: the number of cores).
    """

    def __init__(self, workers: int | None = None) -> None:
        self.workers = max(1, int(workers or os.cpu_count() or 1))
        self.description = f"{self.workers} local worker process{'es' if self.workers != 1 else ''}"
        self._pool = self._start()

    def _start(self) -> cf.ProcessPoolExecutor:
        for name, value in WORKER_ENV.items():
            os.environ.setdefault(name, value)  # inherited by the spawned workers
        return cf.ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"), initializer=_init_worker)

    def submit(self, fn: Callable[..., Any], arg: Any, key: str) -> Any:
        return self._pool.submit(fn, arg)

    def wait(self, futures: Iterable[Any]) -> tuple[set[Any], set[Any]]:
        done, pending = cf.wait(list(futures), return_when=cf.FIRST_COMPLETED)
        return set(done), set(pending)

    def is_lost(self, exc: BaseException) -> bool:
        return isinstance(exc, LOST)

    def restart(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)
        self._pool = self._start()

    def close(self) -> None:
        # Do not wait for running tasks (an interrupted sweep must stop now); kill what is left.
        processes = list(getattr(self._pool, "_processes", {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for proc in processes:
            if proc.is_alive():
                proc.terminate()
        for proc in processes:
            proc.join(timeout=5)


class DaskEngine:
    """Tasks on a Dask distributed cluster.

    Parameters
    ----------
    address
        The scheduler's address (``tcp://host:port``), or None with ``client``.
    client
        A ``distributed.Client`` the caller made (e.g. on a ``LocalCluster``); not closed by :meth:`close`.
    retries
        Times the scheduler re-runs a task whose worker died.
    timeout
        Seconds to wait for the scheduler.
    """

    def __init__(self, address: str | None = None, *, client: Any = None, retries: int = 3, timeout: float = 30.0) -> None:
        import distributed

        self._distributed = distributed
        self._own = client is None
        if client is None:
            from ..errors import InputError

            try:
                client = distributed.Client(address, timeout=timeout)
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError(f"cannot connect to the Dask scheduler: {exc}", key="--scheduler") from None
        self.client = client
        self.retries = retries
        info = client.scheduler_info()
        workers = info.get("workers", {})
        threads = [w.get("nthreads", 1) for w in workers.values()]
        self.workers = max(1, sum(threads))
        self.description = f"Dask at {client.scheduler.address}: {len(workers)} workers, {self.workers} threads"
        if any(n > 1 for n in threads):
            print(
                "planmpc: warning: Dask workers with several threads run these Python-heavy tasks one at a time "
                "(the GIL); start workers with --nthreads 1",
                file=sys.stderr,
            )
        client.run(_init_worker)

    def submit(self, fn: Callable[..., Any], arg: Any, key: str) -> Any:
        return self.client.submit(fn, arg, key=key, pure=False, retries=self.retries)

    def wait(self, futures: Iterable[Any]) -> tuple[set[Any], set[Any]]:
        done, pending = self._distributed.wait(list(futures), return_when="FIRST_COMPLETED")
        return set(done), set(pending)

    def is_lost(self, exc: BaseException) -> bool:
        from distributed.scheduler import KilledWorker

        return isinstance(exc, (KilledWorker, cf.CancelledError))

    def restart(self) -> None:
        """Nothing to do: the scheduler replaces lost workers' tasks itself."""

    def close(self) -> None:
        if self._own:
            self.client.close()
