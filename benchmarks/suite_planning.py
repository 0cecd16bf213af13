"""Planning benchmarks: the heuristic against ruckig section by section, and trajectory sampling."""

from __future__ import annotations

import subprocess
import sys
import tempfile
from functools import partial
from pathlib import Path

import numpy as np

from planmpc.planning import plan_heuristic, two_pass
from planmpc.planning.bounds import problem_bounds
from planmpc.planning.ruckig_profile import ruckig_section_durations

from .generate import problem_toml, random_problem
from .harness import BenchResult, compare, measure, progress


def run(quick: bool) -> list[BenchResult]:
    """Heuristic planning of 10 / 100 / 1000-section paths vs ruckig one section at a time; sampling rate."""
    results: list[BenchResult] = []
    runs = 15 if quick else 60
    for n in (10, 100, 1000):
        problem = random_problem(n, seed=n)
        plan = plan_heuristic(problem)
        assert plan.ok, plan.message
        bounds = problem_bounds(problem)
        v = plan.junction_v
        lengths = problem.path.section_lengths
        progress(f"heuristic vs ruckig, {n} sections")
        b = problem.path.section_lengths
        results.append(
            compare(
                f"heuristic two passes, {n} sections",
                partial(two_pass, b, bounds.v_cap, bounds.a_limit, 0.0, 0.0),
                f"ruckig per section, {n} sections",
                partial(ruckig_section_durations, lengths, v[:-1], v[1:], bounds.v_cap, bounds.a_limit),
                runs=runs,
                batch=max(1, 200 // n),
                note="junction speeds and regions only",
            )[1]
        )
        results.extend(
            compare(
                f"heuristic plan_heuristic, {n} sections",
                partial(plan_heuristic, problem),
                f"ruckig per section, {n} sections",
                partial(ruckig_section_durations, lengths, v[:-1], v[1:], bounds.v_cap, bounds.a_limit),
                runs=runs,
                batch=max(1, 200 // n),
                note="with the trajectory and the section table",
                baseline_note=f"{n} 1-DoF ruckig calls from Python",
            )
        )
    traj = plan_heuristic(random_problem(100, seed=7)).trajectory
    assert traj is not None
    t = np.linspace(0.0, traj.duration, 10_000)
    progress("trajectory sampling")
    r = measure("trajectory sampling, 10000 samples", lambda: traj.at_time(t), runs=runs)
    rate = 10_000 / (r.median_ms / 1e3)
    results.append(BenchResult(r.name, r.median_ms, r.p95_ms, r.runs, note=f"{rate / 1e6:.2f} M samples/s (100 sections)"))
    results.append(_plan_command_wall(runs=3 if quick else 10))
    return results


def _plan_command_wall(runs: int) -> BenchResult:
    """Wall time of ``planmpc plan FILE --json`` on a 200-section problem, in a fresh interpreter."""
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "random-200.toml"
        f.write_text(problem_toml(random_problem(200, seed=1)))
        cmd = [sys.executable, "-m", "planmpc", "plan", str(f), "--json"]
        progress("planmpc plan --json, 200 sections (fresh process)")
        r = measure(
            "planmpc plan --json, 200 sections",
            lambda: subprocess.run(cmd, check=True, capture_output=True),
            runs=runs,
            warmup=1,
        )
    return BenchResult(r.name, r.median_ms, r.p95_ms, r.runs, note="wall time of a fresh process, imports included")
