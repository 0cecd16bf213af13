"""Benchmark harness: time calls, pair them with a baseline run in the same process, report.

Each entry reports the median and 95th percentile of the wall time of one
call (ms). An entry with a baseline is timed interleaved with it (A, B, A, B,
...) so that both see the same machine state, and reports
``ratio = median / baseline median`` (below 1: faster than the baseline).
Only converged calls count: a benchmarked function that fails raises, and the
suite reports the failure instead of a time.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class BenchResult:
    """One benchmark entry.

    Attributes
    ----------
    name : what was timed
    median_ms, p95_ms : per call (ms)
    runs : number of timed calls
    baseline : name of the entry it is compared with, if any
    ratio : median_ms / baseline's median_ms, if there is a baseline
    note : units or context (e.g. "per step", "real-time factor 350x")
    """

    name: str
    median_ms: float
    p95_ms: float
    runs: int
    baseline: str | None = None
    ratio: float | None = None
    note: str = ""

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return asdict(self)


def progress(message: str) -> None:
    """One progress line on stderr."""
    from planmpc.progress import note

    note("bench", message)


def _summary(times_ms: list[float]) -> tuple[float, float]:
    arr = np.asarray(times_ms)
    return float(np.median(arr)), float(np.percentile(arr, 95))


def time_calls(fn: Callable[[], Any], *, runs: int, warmup: int = 2, batch: int = 1) -> list[float]:
    """Wall times (ms per call) of ``runs`` timed batches of ``batch`` calls each, after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        for _ in range(batch):
            fn()
        out.append(1e3 * (time.perf_counter() - t0) / batch)
    return out


def measure(name: str, fn: Callable[[], Any], *, runs: int, warmup: int = 2, batch: int = 1, note: str = "") -> BenchResult:
    """Time ``fn`` alone."""
    times = time_calls(fn, runs=runs, warmup=warmup, batch=batch)
    med, p95 = _summary(times)
    return BenchResult(name, med, p95, runs, note=note)


def compare(
    name: str,
    fn: Callable[[], Any],
    baseline_name: str,
    baseline_fn: Callable[[], Any],
    *,
    runs: int,
    warmup: int = 2,
    batch: int = 1,
    baseline_batch: int | None = None,
    note: str = "",
    baseline_note: str = "",
) -> list[BenchResult]:
    """Time ``fn`` against ``baseline_fn``, interleaved; returns [baseline entry, entry with ratio]."""
    for _ in range(warmup):
        fn()
        baseline_fn()
    a, b = [], []
    bb = batch if baseline_batch is None else baseline_batch
    for _ in range(runs):
        a.extend(time_calls(fn, runs=1, warmup=0, batch=batch))
        b.extend(time_calls(baseline_fn, runs=1, warmup=0, batch=bb))
    med_a, p95_a = _summary(a)
    med_b, p95_b = _summary(b)
    return [
        BenchResult(baseline_name, med_b, p95_b, runs, note=baseline_note),
        BenchResult(name, med_a, p95_a, runs, baseline=baseline_name, ratio=med_a / med_b, note=note),
    ]


def compare_to(
    baseline_name: str,
    baseline_fn: Callable[[], Any],
    entries: list[tuple[str, Callable[[], Any], str]],
    *,
    runs: int,
    warmup: int = 2,
    baseline_note: str = "",
) -> list[BenchResult]:
    """Time several ``(name, fn, note)`` entries against one baseline, interleaved (B, A1, A2, ..., B, ...).

    Returns [baseline entry, entries with their ratios to it].
    """
    for _ in range(warmup):
        baseline_fn()
        for _, fn, _ in entries:
            fn()
    base: list[float] = []
    times: list[list[float]] = [[] for _ in entries]
    for _ in range(runs):
        base.extend(time_calls(baseline_fn, runs=1, warmup=0))
        for k, (_, fn, _) in enumerate(entries):
            times[k].extend(time_calls(fn, runs=1, warmup=0))
    med_b, p95_b = _summary(base)
    out = [BenchResult(baseline_name, med_b, p95_b, runs, note=baseline_note)]
    for (name, _, note), t in zip(entries, times):
        med, p95 = _summary(t)
        out.append(BenchResult(name, med, p95, runs, baseline=baseline_name, ratio=med / med_b, note=note))
    return out


def format_table(results: list[BenchResult]) -> str:
    """A markdown table of the results."""
    lines = [
        "| benchmark | median ms | p95 ms | runs | baseline | ratio | note |",
        "|---|---:|---:|---:|---|---:|---|",
    ]
    for r in results:
        ratio = f"{r.ratio:.3g}" if r.ratio is not None else ""
        lines.append(
            f"| {r.name} | {r.median_ms:.4g} | {r.p95_ms:.4g} | {r.runs} | {r.baseline or ''} | {ratio} | {r.note} |"
        )
    return "\n".join(lines)
