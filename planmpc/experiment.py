"""The paper's experiment, made quantitative: low level only, NMPC, and combined control on one problem.

The three controllers run on the same problem with the same sensor-noise seed:

- ``low``: the paper's low level alone (heuristic profile, adaptive wheel PIDs,
  no position feedback): Fig. 9;
- ``nmpc``: NMPC path tracking over the adaptive PIDs at the floor's nominal mu,
  without slip detection (the ablation);
- ``combined``: NMPC + slip detection + friction map + replanning: Fig. 10.

:func:`run_experiment` returns the runs and the metrics; :func:`experiment_metrics`
the JSON-ready table; the figures and the report are written by
:mod:`planmpc.report.experiment_report`. Nothing here imports matplotlib.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from .problem import Problem
from .sim.patch_estimates import MU_SETTLE, MU_TOLERANCE, PatchEstimate, patch_estimates  # noqa: F401 (re-exported)
from .sim.result import SimResult
from .sim.simulator import simulate

#: The controllers of the experiment, in the order they run and are reported.
CONTROLLERS: tuple[str, ...] = ("low", "nmpc", "combined")

@dataclass(frozen=True)
class ExperimentResult:
    """The three runs of one problem and seed, and the friction-estimate check.

    Attributes
    ----------
    problem : the problem
    seed : sensor-noise seed
    runs : controller name -> its simulation
    patches : the combined controller's estimate on each patch (empty without a combined run)
    """

    problem: Problem
    seed: int
    runs: dict[str, SimResult]
    patches: tuple[PatchEstimate, ...] = field(default=())


def run_experiment(
    problem: Problem,
    seed: int = 0,
    controllers: Sequence[str] = CONTROLLERS,
    progress: Callable[[str], None] | None = None,
) -> ExperimentResult:
    """Run each controller on ``problem`` with sensor-noise ``seed``."""
    runs: dict[str, SimResult] = {}
    for name in controllers:
        if progress is not None:
            progress(f"{problem.name}: running {name}")
        runs[name] = simulate(problem, name, seed=seed)
        if progress is not None:
            r = runs[name]
            progress(
                f"{problem.name}: {name} {r.status.value} in {r.time:.2f} s, max error {r.error_max:.3f} m "
                f"({r.wall_time:.1f} s wall)"
            )
    patches = runs["combined"].mu_patches if "combined" in runs else ()
    return ExperimentResult(problem, seed, runs, patches)


def experiment_metrics(result: ExperimentResult) -> dict[str, Any]:
    """The metrics as a JSON-ready object: one entry per controller, the friction check, the ratios."""
    per = {name: run.as_dict() for name, run in result.runs.items()}
    out: dict[str, Any] = {"problem": result.problem.name, "seed": result.seed, "controllers": per}
    if "low" in result.runs and "combined" in result.runs:
        low, comb = result.runs["low"], result.runs["combined"]
        out["low_over_combined_max_error"] = low.error_max / max(comb.error_max, 1e-9)
    out["mu_patches"] = [p.as_dict() for p in result.patches]
    return out


def metrics_table(result: ExperimentResult) -> str:
    """The metrics as a markdown table (one row per controller)."""
    lines = [
        "| controller | completed | time s | max error m | RMS error m | final error m | slip time s | slip events | MPC median ms | MPC p95 ms | MPC failures | fallbacks | mu estimate |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, r in result.runs.items():
        m = r.mpc
        mu = "" if r.mu_estimate is None else f"{r.mu_estimate:.3f}"
        mpc = (f"{m.median_ms:.2f}", f"{m.p95_ms:.2f}", str(m.failures), str(m.fallbacks)) if m.solves else ("", "", "", "")
        lines.append(
            f"| {name} | {'yes' if r.completed else 'no (' + r.status.value + ')'} | {r.time:.2f} | {r.error_max:.3f} | "
            f"{r.error_rms:.3f} | {r.error_final:.3f} | {r.slip_time:.2f} | {r.slip_events} | {' | '.join(mpc)} | {mu} |"
        )
    return "\n".join(lines)


def patch_table(result: ExperimentResult) -> str:
    """The friction estimate on each patch as a markdown table."""
    if not result.patches:
        return ""
    lines = [
        "| patch s (m) | true mu | reached at t (s) | detected at t (s) | learned while slipping | belief on the patch (median) | worst rel. error | estimate after | back to nominal |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---|",
    ]

    def fmt(x: float | None, spec: str) -> str:
        return "" if x is None else format(x, spec)

    for p in result.patches:
        lines.append(
            f"| {p.s_start:g}-{p.s_end:g} | {p.mu:g} | {fmt(p.t_enter, '.2f')} | {fmt(p.t_detect, '.2f')} | "
            f"{fmt(p.mu_learned, '.3f')} | {fmt(p.mu_median, '.3f')} | {fmt(p.rel_error_worst, '.0%')} | {fmt(p.mu_after, '.3f')} | "
            f"{'' if p.recovered is None else ('yes' if p.recovered else 'no')} |"
        )
    return "\n".join(lines)
