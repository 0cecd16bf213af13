"""The plant and the low level: one control period of the compiled plant, and whole low-mode runs.

Real-time factor = simulated time / wall time of the whole run (planning,
controller set-up, plant, sensors, controller, log). The goal (issue 5): at
least 100 times faster than real time.
"""

from __future__ import annotations

from functools import partial

from planmpc.dynamics.params import PlantParams
from planmpc.dynamics.plant import Plant, rest_state
from planmpc.loader import load_problem
from planmpc.sim.simulator import simulate

from .harness import BenchResult, compare, measure, progress

#: Problems of the whole-run entries.
RUN_PROBLEMS = ("paper-fig4", "heavy-load", "paper-course")


def run(quick: bool) -> list[BenchResult]:
    """The suite's entries."""
    robot = load_problem("paper-fig4").robot
    params = PlantParams.from_robot(robot)
    fast = Plant(params, rest_state(0, 0, 0), 0.01)
    slow = Plant(params, rest_state(0, 0, 0), 0.01, compile=False)
    volts = (8.0, 6.0)
    results = compare(
        f"plant period, compiled ({fast.substeps} RK4 steps of {1e3 * fast.step:g} ms)",
        lambda: fast.advance(volts),
        "plant period, CasADi virtual machine",
        lambda: slow.advance(volts),
        runs=10 if quick else 30,
        batch=50 if quick else 200,
        baseline_batch=10 if quick else 40,
        note="per 10 ms of simulated time",
        baseline_note="per 10 ms of simulated time",
    )
    for name in RUN_PROBLEMS[:2] if quick else RUN_PROBLEMS:
        problem = load_problem(name)
        progress(f"low-mode run {name}")
        sim_time = simulate(problem, "low").time
        entry = measure(f"low-mode run {name} (whole run)", partial(simulate, problem, "low"), runs=3 if quick else 7, warmup=1)
        rtf = sim_time / (entry.median_ms * 1e-3)
        p95 = sim_time / (entry.p95_ms * 1e-3)
        results.append(
            BenchResult(
                entry.name, entry.median_ms, entry.p95_ms, entry.runs,
                note=f"{sim_time:.2f} s simulated: {rtf:.0f}x real time (median), {p95:.0f}x (p95)",
            )
        )
    return results
