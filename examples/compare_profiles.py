"""Compare the paper's heuristic, the jerk-limited ruckig profile and the traction-aware optimum.

Run: ``python examples/compare_profiles.py [PROBLEM]`` (a bundled problem's
name or a problem file; default ``paper-course``; about a second).
"""

from __future__ import annotations

import sys

import planmpc


def main(name: str) -> None:
    problem = planmpc.load_problem(name)
    comparison = planmpc.compare(problem)
    if comparison.failures:
        print("no profile: " + "; ".join(comparison.failures))
        return
    print(f"{problem.name} ({problem.path.length:.2f} m)")
    print(f"{'method':>10} {'time s':>8} {'friction use':>13} {'worst excess':>22}")
    for method, result in comparison.methods.items():
        if result.check is None:  # no failures means every method planned, so each has a check
            continue
        worst, excess = result.check.worst()
        print(f"{method:>10} {result.plan.total_time:8.2f} {result.check.friction_use_max:13.3f} {worst + ' ' + format(excess, '.3g'):>22}")
    # Where the heuristic asks more of the floor than it gives:
    heuristic = comparison.methods["heuristic"].check
    if heuristic is None:
        return
    over = heuristic.s[heuristic.friction_use > 1.0]
    if len(over):
        breaks = [0, *[i + 1 for i in range(len(over) - 1) if over[i + 1] - over[i] > 0.5], len(over)]
        spans = ", ".join(f"{over[a]:.2f}-{over[b - 1]:.2f} m" for a, b in zip(breaks[:-1], breaks[1:]))
        print(f"the heuristic would slip on s = {spans}")
    extra = comparison.methods["optimal"].plan.total_time - comparison.methods["heuristic"].plan.total_time
    print(f"keeping every wheel in its friction circle costs {extra:.2f} s")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "paper-course")
