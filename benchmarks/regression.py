"""Benchmark ratios judged against a committed baseline: what CI fails on.

Absolute times depend on the machine and on what else runs on it; a benchmark
entry timed against its in-run baseline (interleaved, :func:`.harness.compare`,
or the same problem in the same process) reports ``ratio = median / baseline's
median``, and the machine's speed cancels in it. A baseline file holds those
ratios; :func:`compare_ratios` judges a run against it: an entry whose ratio
grew by more than ``max_slowdown`` (2 by default: this machine's ratios vary
by up to about 1.5 between runs) has regressed.

Baseline file (JSON)::

    {"quick": true, "max_slowdown": 2.0, "ratios": {"<entry name>": 0.0122, ...}}

:func:`load_ratios` also reads the output of ``planmpc bench --json``, so two
runs can be compared directly.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any

from planmpc.errors import InputError

from .harness import BenchResult

#: Slowdown of a ratio beyond which an entry has regressed (judging noisy machines: a 3x slowdown fails, noise does not).
MAX_SLOWDOWN = 2.0


class Verdict(str, Enum):
    """How one entry compares with the baseline."""

    OK = "ok"
    FASTER = "faster"  # the ratio fell by more than the slowdown factor (worth a new baseline)
    REGRESSED = "regressed"
    NEW = "new"  # in this run, not in the baseline
    MISSING = "missing"  # in the baseline, not in this run


@dataclass(frozen=True)
class RatioChange:
    """One entry's ratio now and in the baseline.

    Attributes
    ----------
    name : the entry
    baseline_ratio, ratio : the ratios (None where the entry is absent)
    change : ratio / baseline_ratio (None unless both exist)
    verdict : see :class:`Verdict`
    """

    name: str
    baseline_ratio: float | None
    ratio: float | None
    change: float | None
    verdict: Verdict


def ratios_of(results: Iterable[BenchResult]) -> dict[str, float]:
    """The entries with a ratio, by name."""
    return {r.name: float(r.ratio) for r in results if r.ratio is not None and math.isfinite(r.ratio) and r.ratio > 0}


def baseline_document(results: Iterable[BenchResult], quick: bool, max_slowdown: float = MAX_SLOWDOWN) -> dict[str, Any]:
    """The baseline file's content for a run."""
    return {"quick": quick, "max_slowdown": max_slowdown, "ratios": dict(sorted(ratios_of(results).items()))}


def load_ratios(path: str | Path) -> tuple[dict[str, float], dict[str, Any]]:
    """The ratios of a baseline file or of a ``planmpc bench --json`` output, and the document itself.

    Raises
    ------
    InputError
        For a missing or unreadable file, or one that holds no ratios.
    """
    try:
        doc = json.loads(Path(path).read_text())
    except OSError as exc:
        raise InputError(f"cannot read the benchmark baseline: {exc.strerror or exc}", file=path) from None
    except ValueError as exc:
        raise InputError(f"expected a JSON benchmark baseline, got invalid JSON ({exc})", file=path) from None
    if isinstance(doc, dict) and isinstance(doc.get("ratios"), dict):
        raw = doc["ratios"]
    elif isinstance(doc, dict) and isinstance(doc.get("benchmarks"), list):
        raw = {b.get("name"): b.get("ratio") for b in doc["benchmarks"] if isinstance(b, dict) and b.get("ratio") is not None}
    else:
        raise InputError("expected a baseline ({\"ratios\": {...}}) or the output of 'planmpc bench --json'", file=path)
    ratios: dict[str, float] = {}
    for name, value in raw.items():
        if not isinstance(name, str) or isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 or not math.isfinite(value):
            raise InputError(f"expected a positive ratio, got {value!r}", file=path, key=f"ratios.{name}")
        ratios[name] = float(value)
    return ratios, doc


def results_of(doc: dict[str, Any], path: str | Path) -> list[BenchResult]:
    """The entries of a saved ``planmpc bench --json`` document.

    Raises
    ------
    InputError
        When ``doc`` has no ``benchmarks`` list, or an entry lacks a name or its times.
    """
    entries = doc.get("benchmarks") if isinstance(doc, dict) else None
    if not isinstance(entries, list):
        raise InputError("expected the output of 'planmpc bench --json' (a 'benchmarks' list)", file=path)
    fields = BenchResult.__dataclass_fields__
    out: list[BenchResult] = []
    for i, entry in enumerate(entries):
        try:
            out.append(BenchResult(**{k: v for k, v in entry.items() if k in fields}))
        except (TypeError, AttributeError):
            raise InputError("expected an object with name, median_ms, p95_ms and runs", file=path, key=f"benchmarks[{i}]") from None
    return out


def compare_ratios(ratios: dict[str, float], baseline: dict[str, float], max_slowdown: float = MAX_SLOWDOWN) -> list[RatioChange]:
    """Each entry of the run and of the baseline, judged (baseline order, then the new entries)."""
    out: list[RatioChange] = []
    for name, base in baseline.items():
        now = ratios.get(name)
        if now is None:
            out.append(RatioChange(name, base, None, None, Verdict.MISSING))
            continue
        change = now / base
        verdict = Verdict.REGRESSED if change > max_slowdown else Verdict.FASTER if change < 1.0 / max_slowdown else Verdict.OK
        out.append(RatioChange(name, base, now, change, verdict))
    out += [RatioChange(name, None, now, None, Verdict.NEW) for name, now in ratios.items() if name not in baseline]
    return out


def regressed(changes: Iterable[RatioChange]) -> list[RatioChange]:
    """The entries that regressed."""
    return [c for c in changes if c.verdict is Verdict.REGRESSED]


def format_changes(changes: list[RatioChange], max_slowdown: float = MAX_SLOWDOWN) -> str:
    """A markdown table of the changes, and one line saying what fails."""

    def num(x: float | None) -> str:
        return "" if x is None else f"{x:.3g}"

    lines = ["| benchmark | baseline ratio | ratio | change | verdict |", "|---|---:|---:|---:|---|"]
    for c in changes:
        change = "" if c.change is None else f"{c.change:.2f}x"
        lines.append(f"| {c.name} | {num(c.baseline_ratio)} | {num(c.ratio)} | {change} | {c.verdict.value} |")
    bad = regressed(changes)
    judged = sum(1 for c in changes if c.change is not None)
    if bad:
        lines.append(f"\n{len(bad)} of {judged} ratios regressed by more than {max_slowdown:g}x: " + ", ".join(c.name for c in bad))
    else:
        lines.append(f"\nno ratio regressed by more than {max_slowdown:g}x ({judged} compared)")
    return "\n".join(lines)
